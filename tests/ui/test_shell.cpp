// The shell in a headless ImGui context: panels move between zones and back, float, and the
// layout resets; undo and redo of a slider edit.

#include <doctest/doctest.h>

#include "face/face_model.hpp"
#include "shipped_face.hpp"
#include "ui/muscles_driver.hpp"
#include "ui/panel_au_library.hpp"
#include "ui/panel_muscles.hpp"
#include "ui/shell.hpp"
#include "ui/suite_state.hpp"

using namespace facsimile;
using facsimile::test::shippedFace;

namespace {

// Runs frames of the whole shell (it lays out its own windows, so no harness window).
void shellFrames(ui::Shell& shell, int count = 2) {
    for (int i = 0; i < count; ++i) {
        ImGui::NewFrame();
        shell.frame();
        ImGui::Render();
    }
}

std::vector<std::unique_ptr<ui::Panel>> twoPanels() {
    std::vector<std::unique_ptr<ui::Panel>> panels;
    panels.push_back(std::make_unique<ui::MusclesPanel>());
    panels.push_back(std::make_unique<ui::AuLibraryPanel>());
    return panels;
}

}  // namespace

TEST_CASE("a panel moves to another zone and back") {
    test::ImGuiHarness ui(ImVec2(1280, 800));
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    ui::Shell shell(state, twoPanels(), {});
    shellFrames(shell);
    CHECK(shell.lastDrawnIn("Muscles") == "##zone-left");

    shell.movePanel("Muscles", ui::Zone::Right);
    shellFrames(shell);
    CHECK(shell.lastDrawnIn("Muscles") == "##zone-right");
    CHECK(shell.lastDrawnIn("AU Library") == "##zone-left");

    shell.floatPanel("Muscles", true);
    shellFrames(shell);
    CHECK(shell.lastDrawnIn("Muscles") == "Muscles");

    shell.movePanel("Muscles", ui::Zone::Left);
    shellFrames(shell);
    CHECK(shell.lastDrawnIn("Muscles") == "##zone-left");

    // Placement is part of the settings, and Reset layout brings the defaults back.
    shell.movePanel("AU Library", ui::Zone::Bottom);
    ui::Settings saved = shell.captureSettings();
    CHECK(saved.panels.at("AU Library").zone == ui::Zone::Bottom);
    shell.resetLayout();
    shellFrames(shell);
    CHECK(shell.lastDrawnIn("AU Library") == "##zone-left");
    shell.applySettings(saved);
    shellFrames(shell);
    CHECK(shell.lastDrawnIn("AU Library") == "##zone-bottom");
}

TEST_CASE("undo and redo of a slider edit") {
    test::ImGuiHarness ui(ImVec2(420, 800));
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    ui::MusclesPanel panel;
    auto body = [&] { panel.draw(state); };
    ImGuiIO& io = ImGui::GetIO();
    std::size_t zygomatic = *shippedFace().rig.channelIndex("Left_Zygomatic_Major");
    auto hit = test::clickFirstSlider(ui, state, panel, 230);
    REQUIRE(hit);
    REQUIRE(hit->channel == static_cast<int>(zygomatic));
    float y = hit->position.y;
    float first = state.activations[zygomatic];
    io.MousePos = ImVec2(230, y);
    io.MouseDown[0] = true;
    ui.frame(body);
    for (int step = 0; step < 5; ++step) {
        io.MousePos.x += 10;
        ui.frame(body);
    }
    io.MouseDown[0] = false;
    ui.frame(body);
    float dragged = state.activations[zygomatic];
    CHECK(dragged > first);

    REQUIRE(state.canUndo());
    CHECK(state.undoLabel() == "move Left_Zygomatic_Major");
    state.undo();
    CHECK(state.activations[zygomatic] == first);
    state.undo();
    CHECK(state.activations[zygomatic] == 0.0f);
    state.redo();
    CHECK(state.activations[zygomatic] == first);
    state.redo();
    CHECK(state.activations[zygomatic] == dragged);
    CHECK_FALSE(state.canRedo());
}

TEST_CASE("undo covers AU library changes") {
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    state.setActivation(0, 1.0f);
    REQUIRE(state.recordFromSliders(facs::AuKey(12)));
    CHECK(state.library.contains(facs::AuKey(12)));
    state.undo();
    CHECK_FALSE(state.library.contains(facs::AuKey(12)));
    CHECK_FALSE(state.library_dirty);
    state.redo();
    CHECK(state.library.contains(facs::AuKey(12)));
    REQUIRE(state.deleteUnit(facs::AuKey(12)));
    state.undo();
    CHECK(state.library.contains(facs::AuKey(12)));
}
