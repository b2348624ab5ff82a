#pragma once
// AU Library: every FACS code with its name and whether it is calibrated, combinations too;
// record the current sliders as an AU, modify, delete, preview at an intensity; open, save and
// save as. Unsaved changes are marked (and guarded on quit by the shell).

#include "ui/panel.hpp"

namespace facsimile::ui {

class AuLibraryPanel : public Panel {
public:
    AuLibraryPanel() { zone = Zone::Left; }
    const char* title() const override { return "AU Library"; }
    void draw(SuiteState& state) override;

    /// The AU the record button acts on, as typed ("12", "1+4"). Starts empty so a first click
    /// cannot overwrite a calibrated AU by accident.
    char record_key[32] = "";
    float preview_intensity = 1.0f;
    bool show_uncalibrated = true;

private:
    void drawFileRow(SuiteState& state);
    void drawRecordRow(SuiteState& state);
    void drawTable(SuiteState& state);
    char path_buffer_[512] = "";
    std::string pending_delete_;
};

}  // namespace facsimile::ui
