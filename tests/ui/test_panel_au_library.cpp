// The AU Library panel in a headless ImGui context: a user sets the sliders, records them as an
// AU with the panel's button, and saves the library with the Save button.

#include <doctest/doctest.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "face/face_model.hpp"
#include "shipped_face.hpp"
#include "ui/imgui_harness.hpp"
#include "ui/panel_au_library.hpp"
#include "ui/suite_state.hpp"

using namespace facsimile;
using facsimile::test::shippedFace;

namespace {

// One folder per test case: ctest runs test cases of this file in parallel processes.
struct TempDir {
    std::filesystem::path path = std::filesystem::temp_directory_path() /
                                 ("facsimile-ui-library-" + std::to_string(::getpid()) + "-" +
                                  std::to_string(reinterpret_cast<std::uintptr_t>(this)));
    TempDir() {
        std::filesystem::remove_all(path);
        std::filesystem::create_directories(path);
    }
    ~TempDir() { std::filesystem::remove_all(path); }
};

}  // namespace

TEST_CASE("record an AU from the sliders and save the library from the panel") {
    TempDir dir;
    test::ImGuiHarness ui(ImVec2(520, 800));
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    state.library_path = dir.path / "my_library.json";
    const auto& rig = shippedFace().rig;
    state.setActivation(*rig.channelIndex("Left_Zygomatic_Major"),
                        1.1f);  // the lock sets the right one too
    ui::AuLibraryPanel panel;
    std::strcpy(panel.record_key, "12");
    auto body = [&] { panel.draw(state); };

    auto record = ui.locate("###record", body);
    REQUIRE(record);
    ui.click(*record, body);
    const facs::AuEntry* entry = state.library.find(12);
    REQUIRE(entry);
    CHECK(entry->muscles.size() == 2);
    CHECK(entry->muscles.at("Left_Zygomatic_Major") == doctest::Approx(1.1));
    CHECK(entry->muscles.at("Right_Zygomatic_Major") == doctest::Approx(1.1));
    CHECK(state.library_dirty);

    auto save = ui.locate("Save", body);
    REQUIRE(save);
    ui.click(*save, body);
    CHECK_FALSE(state.library_dirty);
    REQUIRE(std::filesystem::exists(state.library_path));
    facs::AuLibrary reloaded = facs::AuLibrary::load(state.library_path, facs::fromRig(rig));
    REQUIRE(reloaded.find(12));
    CHECK(reloaded.find(12)->muscles.at("Right_Zygomatic_Major") == doctest::Approx(1.1));

    // Moving the sliders and recording again modifies the AU in place.
    state.setActivation(*rig.channelIndex("Left_Zygomatic_Major"), 0.7f);
    ui.click(*ui.locate("###record", body), body);
    CHECK(state.library.find(12)->muscles.at("Left_Zygomatic_Major") == doctest::Approx(0.7));
    CHECK(state.library.size() == 1);
    CHECK(state.library_dirty);
}

TEST_CASE("recording with every slider at zero is refused with a message") {
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    CHECK_FALSE(state.recordFromSliders(facs::AuKey(12)));
    CHECK(state.status_is_error);
    CHECK(state.library.empty());
}

TEST_CASE("a broken library file is reported and the library in memory is kept") {
    TempDir dir;
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    state.setActivation(0, 1.0f);
    REQUIRE(state.recordFromSliders(facs::AuKey(12)));
    auto broken = dir.path / "broken.json";
    {
        std::ofstream out(broken);
        out << R"({"format": "facsimile.au-library", "version": 1, "units": {"12": {"muscles": {"Left_Zygo)";
    }
    CHECK_FALSE(state.openLibrary(broken));
    CHECK(state.status_is_error);
    CHECK(state.status.find("broken.json") != std::string::npos);
    CHECK(state.library.find(12));
}

TEST_CASE("a failed save leaves the old file and says why") {
    TempDir dir;
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    state.setActivation(0, 1.0f);
    REQUIRE(state.recordFromSliders(facs::AuKey(12)));
    auto target = dir.path / "library.json";
    REQUIRE(state.saveLibrary(target));
    std::string before;
    {
        std::ifstream in(target);
        before.assign(std::istreambuf_iterator<char>(in), {});
    }
    // Its folder replaced by a file: the save must fail without touching anything.
    CHECK_FALSE(state.saveLibrary(dir.path / "library.json" / "inside.json"));
    CHECK(state.status_is_error);
    std::ifstream in(target);
    std::string after(std::istreambuf_iterator<char>(in), {});
    CHECK(before == after);
}

TEST_CASE("a save that fails says why, keeps the old file and leaves the library unsaved") {
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    const std::filesystem::path folder = std::filesystem::temp_directory_path() /
                                         ("facsimile-ui-save-" + std::to_string(::getpid()));
    std::filesystem::create_directories(folder);
    const std::filesystem::path target = folder / "au_library.json";
    { std::ofstream(target) << "old library"; }
    state.setActivation(*shippedFace().rig.channelIndex("Jaw"), 0.5f);
    REQUIRE(state.recordFromSliders(facs::AuKey(26)));
    REQUIRE(state.library_dirty);

    // A directory where the file should go: the rename cannot replace it, for root too.
    const std::filesystem::path blocked = folder / "blocked.json";
    std::filesystem::create_directory(blocked);
    CHECK_FALSE(state.saveLibrary(blocked));
    CHECK(state.status_is_error);
    CHECK(state.status.find("cannot save " + blocked.string()) == 0);
    CHECK(state.library_dirty);  // so Ctrl+Q still asks before quitting
    CHECK(std::filesystem::is_directory(blocked));
    std::ifstream old(target);
    std::string contents((std::istreambuf_iterator<char>(old)), std::istreambuf_iterator<char>());
    CHECK(contents == "old library");
    std::size_t leftovers = 0;
    for (const auto& entry : std::filesystem::directory_iterator(folder))
        leftovers += entry.path().filename().string().find(".tmp-") != std::string::npos;
    CHECK(leftovers == 0);
    std::filesystem::remove_all(folder);
}
