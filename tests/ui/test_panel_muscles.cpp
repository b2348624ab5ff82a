// The Muscles panel in a headless ImGui context: every channel is there, and clicking a slider
// moves the face's activations (and the mirror's, with the symmetry lock).

#include <doctest/doctest.h>

#include "face/face_model.hpp"
#include "shipped_face.hpp"
#include "ui/muscles_driver.hpp"
#include "ui/panel_muscles.hpp"
#include "ui/suite_state.hpp"

using namespace facsimile;
using facsimile::test::shippedFace;

TEST_CASE("clicking a muscle slider sets it and, with the symmetry lock, its mirror") {
    test::ImGuiHarness ui(ImVec2(420, 800));
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    ui::MusclesPanel panel;
    auto hit = test::clickFirstSlider(ui, state, panel, 230);
    REQUIRE(hit);
    int channel = hit->channel;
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
    auto hit = test::clickFirstSlider(ui, state, panel, 230);
    REQUIRE(hit);
    int channel = hit->channel;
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
