#pragma once
// Blender / Mixer inspector: the input AU set, every co-occurrence rule that fired and what it
// changed, the refined set, and a table of each channel's value per AU beside the mixed value
// (the paper's Tables 2 and 3), with the average/maximum switch.

#include "ui/panel.hpp"

namespace facsimile::ui {

class InspectorPanel : public Panel {
public:
    InspectorPanel() { zone = Zone::Right; }
    const char* title() const override { return "Blender / Mixer"; }
    void draw(SuiteState& state) override;

    bool show_all_channels = false;
};

}  // namespace facsimile::ui
