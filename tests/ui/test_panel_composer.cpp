// The Expression composer and the Blender/Mixer inspector in a headless ImGui context.

#include <doctest/doctest.h>

#include "face/face_model.hpp"
#include "shipped_face.hpp"
#include "ui/imgui_harness.hpp"
#include "ui/panel_composer.hpp"
#include "ui/panel_inspector.hpp"
#include "ui/suite_state.hpp"

using namespace facsimile;
using facsimile::test::shippedFace;

namespace {

ui::SuiteState stateWithLibrary() {
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    facs::AuLibrary library(facs::fromRig(shippedFace().rig));
    library.record(facs::AuKey(12), {{"Left_Zygomatic_Major", 1.2f}, {"Right_Zygomatic_Major", 1.2f}});
    library.record(facs::AuKey(26), {{"Jaw", 0.5f}});
    state.library = library;
    return state;
}

}  // namespace

TEST_CASE("the FACS text drives the face, and the chips drive the text") {
    auto state = stateWithLibrary();
    test::ImGuiHarness ui(ImVec2(500, 700));
    ui::ComposerPanel composer;
    composer.setText(state, "12C+26");
    REQUIRE(state.composed.units.size() == 2);
    CHECK(state.composed.units[0].intensity == doctest::Approx(0.6));
    const auto& rig = shippedFace().rig;
    CHECK(state.activations[*rig.channelIndex("Left_Zygomatic_Major")] == doctest::Approx(0.72));
    CHECK(state.activations[*rig.channelIndex("Jaw")] == doctest::Approx(0.5));

    // A chip edit (here made on the state, as the slider does) shows up in the text field.
    state.composed.units[0].intensity = 1.0f;
    state.reevaluate();
    std::string shown;
    ui.frame([&] {
        composer.draw(state);
        shown = facs::formatFacs(state.composed);
    });
    CHECK(shown == "12+26");
    CHECK(state.activations[*rig.channelIndex("Left_Zygomatic_Major")] == doctest::Approx(1.2));
}

TEST_CASE("bad FACS text gives the position and the reason and keeps the face") {
    auto state = stateWithLibrary();
    ui::ComposerPanel composer;
    composer.setText(state, "12");
    auto before = state.activations;
    composer.setText(state, "12+99");
    CHECK(composer.error() == "character 4: AU 99 is not a FACS code");
    CHECK(state.activations == before);
}

TEST_CASE("named presets resolve to their AU sets") {
    auto state = stateWithLibrary();
    ui::ComposerPanel composer;
    composer.setText(state, "table4-happiness");
    CHECK(facs::formatFacs(state.composed) == "1+6+12+14");
    REQUIRE(state.evaluation);
    // AUs the library does not calibrate are reported, not silently dropped.
    CHECK(state.evaluation->uncalibrated.size() == 3);
}

TEST_CASE("the inspector's mixer switch changes the mixed vector") {
    auto state = stateWithLibrary();
    state.library.record(facs::AuKey(6), {{"Left_Zygomatic_Major", 0.4f}});
    state.compose(state.data.expressions.resolve("6+12"));
    const auto& rig = shippedFace().rig;
    auto zygomatic = *rig.channelIndex("Left_Zygomatic_Major");
    CHECK(state.activations[zygomatic] == doctest::Approx(0.8));  // average of 0.4 and 1.2
    test::ImGuiHarness ui(ImVec2(600, 700));
    ui::InspectorPanel inspector;
    auto body = [&] { inspector.draw(state); };
    auto maximum = ui.locate("Maximum", body);
    REQUIRE(maximum);
    ui.click(*maximum, body);
    CHECK(state.mixer == facs::MixerKind::Maximum);
    CHECK(state.activations[zygomatic] == doctest::Approx(1.2));
}
