#pragma once
// Muscles: every rig channel as a live slider, grouped by kind, left/right pairs side by side
// with a symmetry lock; clicking a name selects the channel for the overlay and heat map.

#include <string>
#include <vector>

#include "ui/panel.hpp"

namespace facsimile::ui {

class MusclesPanel : public Panel {
public:
    MusclesPanel() { zone = Zone::Left; }
    const char* title() const override { return "Muscles"; }
    void draw(SuiteState& state) override;

private:
    char filter_[64] = "";
};

}  // namespace facsimile::ui
