// Settings round-trip through JSON; a corrupt file is reported and replaced by the defaults.

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <doctest/doctest.h>

#include "ui/settings.hpp"

using namespace facsimile::ui;

TEST_CASE("settings survive a round trip") {
    Settings s;
    s.layout = LayoutState{300, 420, 180};
    s.panels["Muscles"] = PanelPlacement{Zone::Right, true, false};
    s.panels["AU Library"] = PanelPlacement{Zone::Left, false, true};
    s.window_width = 1280;
    s.window_height = 900;
    s.ui_scale = 1.5f;
    s.wireframe = true;
    s.symmetry_lock = false;
    s.addRecent("/a/library.json");
    s.addRecent("/b/library.json");
    s.addRecent("/a/library.json");  // moves to the front, no duplicate
    Settings back = settingsFromJson(settingsToJson(s));
    CHECK(back == s);
    CHECK(back.recent_files == std::vector<std::string>{"/a/library.json", "/b/library.json"});
}

TEST_CASE("recent files keep the newest eight") {
    Settings s;
    for (int i = 0; i < 12; ++i) s.addRecent("file" + std::to_string(i));
    CHECK(s.recent_files.size() == Settings::kMaxRecent);
    CHECK(s.recent_files.front() == "file11");
}

TEST_CASE("a corrupt settings file gives the defaults and says why") {
    auto dir = std::filesystem::temp_directory_path() / "facsimile-settings-test";
    std::filesystem::create_directories(dir);
    auto path = dir / "settings.json";
    {
        std::ofstream out(path);
        out << "{ badly_formed ";
    }
    LoadedSettings loaded = loadSettings(path);
    CHECK(loaded.settings == Settings{});
    CHECK(loaded.problem.find("settings.json") != std::string::npos);
    CHECK(loaded.problem.find("not valid JSON") != std::string::npos);
    {
        std::ofstream out(path);
        out << R"({"format": "facsimile.settings", "version": 1, "panels": {"Muscles": {"zone": "upstairs"}}})";
    }
    loaded = loadSettings(path);
    CHECK(loaded.problem.find("panels.Muscles.zone") != std::string::npos);
    // A missing file is no problem at all.
    std::filesystem::remove(path);
    loaded = loadSettings(path);
    CHECK(loaded.problem.empty());
    // Saving creates the folder and writes a file that loads back.
    Settings s;
    s.ui_scale = 2.0f;
    saveSettings(dir / "nested" / "settings.json", s);
    CHECK(loadSettings(dir / "nested" / "settings.json").settings.ui_scale == 2.0f);
    std::filesystem::remove_all(dir);
}

TEST_CASE("the settings live in the user's configuration folder") {
    setenv("XDG_CONFIG_HOME", "/tmp/xdg-test", 1);
    CHECK(settingsPath() == std::filesystem::path("/tmp/xdg-test/facsimile/settings.json"));
    unsetenv("XDG_CONFIG_HOME");
    setenv("HOME", "/home/someone", 1);
    CHECK(settingsPath() == std::filesystem::path("/home/someone/.config/facsimile/settings.json"));
}
