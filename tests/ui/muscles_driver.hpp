#pragma once
// Drives the Muscles panel the way a user does: finds the first slider by clicking down the
// left slider column.

#include <optional>

#include "ui/imgui_harness.hpp"
#include "ui/panel_muscles.hpp"
#include "ui/suite_state.hpp"

namespace facsimile::test {

struct SliderHit {
    int channel = -1;
    ImVec2 position;
};

/// Clicks down the column at `x` until a channel changes. A click that changed nothing is
/// repeated, which reopens a group header it may have closed.
inline std::optional<SliderHit> clickFirstSlider(ImGuiHarness& ui, ui::SuiteState& state, ui::MusclesPanel& panel,
                                                 float x) {
    auto body = [&] { panel.draw(state); };
    ui.frame(body);
    for (float y = 40; y < 700; y += 4) {
        std::uint64_t before = state.pose_version;
        ui.click(ImVec2(x, y), body);
        if (state.pose_version != before) {
            for (std::size_t c = 0; c < state.activations.size(); ++c) {
                if (state.activations[c] != 0.0f) return SliderHit{static_cast<int>(c), ImVec2(x, y)};
            }
        }
        ui.click(ImVec2(x, y), body);
    }
    return std::nullopt;
}

}  // namespace facsimile::test
