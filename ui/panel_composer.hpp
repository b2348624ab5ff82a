#pragma once
// Expression composer: AU chips with intensity sliders and a side switch, a FACS text field that
// stays in sync both ways, the named presets, and the paper packet the expression costs.

#include <string>

#include "ui/panel.hpp"

namespace facsimile::ui {

class ComposerPanel : public Panel {
public:
    ComposerPanel() { zone = Zone::Right; }
    const char* title() const override { return "Expression"; }
    void draw(SuiteState& state) override;

    bool live = true;  ///< show the composition on the face as it changes

    /// Replaces the text field and, when it parses, the composed expression.
    void setText(SuiteState& state, const std::string& text, bool undoable = true);
    const std::string& error() const { return error_; }

private:
    void syncTextFrom(const SuiteState& state);
    char text_[256] = "";
    std::string error_;
    std::string last_synced_;
    int add_au_ = 12;
};

}  // namespace facsimile::ui
