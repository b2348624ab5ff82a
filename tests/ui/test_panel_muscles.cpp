// The Muscles panel in a headless ImGui context: every channel is there, and clicking a slider
// moves the face's activations (and the mirror's, with the symmetry lock).

#include <doctest/doctest.h>

#include "face/face_model.hpp"
#include "ui/imgui_harness.hpp"
#include "ui/panel_muscles.hpp"
#include "ui/suite_state.hpp"

using namespace facsimile;

namespace {

const face::FaceModel& shippedFace() {
    static const face::FaceModel model = face::FaceModel::load(std::string(FACSIMILE_TEST_DATA_DIR) + "/face/rig.json");
    return model;
}

// Sweeps clicks down the left slider column until a channel changes; returns its index or -1.
// A click that changed nothing is repeated, which reopens a group header it may have closed.
int clickFirstSlider(test::ImGuiHarness& ui, ui::SuiteState& state, ui::MusclesPanel& panel, float x) {
    auto body = [&] { panel.draw(state); };
    ui.frame(body);
    for (float y = 40; y < 700; y += 4) {
        std::uint64_t before = state.pose_version;
        ui.click(ImVec2(x, y), body);
        if (state.pose_version != before) {
            for (std::size_t c = 0; c < state.activations.size(); ++c) {
                if (state.activations[c] != 0.0f) return static_cast<int>(c);
            }
        }
        ui.click(ImVec2(x, y), body);
    }
    return -1;
}

}  // namespace

TEST_CASE("clicking a muscle slider sets it and, with the symmetry lock, its mirror") {
    test::ImGuiHarness ui(ImVec2(420, 800));
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    ui::MusclesPanel panel;
    int channel = clickFirstSlider(ui, state, panel, 230);
    REQUIRE(channel >= 0);
    const auto& rig = shippedFace().rig;
    CHECK(rig.channel(static_cast<std::size_t>(channel)).name == "Left_Zygomatic_Major");
    float value = state.activations[static_cast<std::size_t>(channel)];
    CHECK(value > 0.0f);
    CHECK(state.activations[*rig.channelIndex("Right_Zygomatic_Major")] == value);
}

TEST_CASE("without the symmetry lock only the slider clicked moves") {
    test::ImGuiHarness ui(ImVec2(420, 800));
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    state.symmetry_lock = false;
    ui::MusclesPanel panel;
    int channel = clickFirstSlider(ui, state, panel, 230);
    REQUIRE(channel >= 0);
    const auto& rig = shippedFace().rig;
    CHECK(state.activations[*rig.channelIndex("Right_Zygomatic_Major")] == 0.0f);
    CHECK(state.activations[static_cast<std::size_t>(channel)] > 0.0f);
}

TEST_CASE("suite state clamps to the channel's range and resets") {
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    auto jaw = *shippedFace().rig.channelIndex("Jaw");
    state.setActivation(jaw, 7.0f);
    CHECK(state.activations[jaw] == 1.0f);
    state.resetActivations();
    for (float v : state.activations) CHECK(v == 0.0f);
}
