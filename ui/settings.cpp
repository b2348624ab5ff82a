#include "ui/settings.hpp"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "facs/atomic_file.hpp"

namespace facsimile::ui {
namespace {

using nlohmann::json;

constexpr const char* kFormat = "facsimile.settings";
constexpr int kVersion = 1;

Zone zoneFromName(const std::string& name, const std::string& field) {
    for (Zone z : kAllZones) {
        if (zoneName(z) == name) return z;
    }
    throw std::runtime_error(field + ": '" + name + "' is not one of left, right, bottom, centre");
}

template <typename T>
void readIf(const json& object, const char* key, T& out, const std::string& path) {
    if (!object.contains(key)) return;
    try {
        out = object.at(key).get<T>();
    } catch (const json::exception&) {
        throw std::runtime_error(path + key + ": has the wrong type");
    }
}

}  // namespace

void Settings::addRecent(const std::string& path) {
    recent_files.erase(std::remove(recent_files.begin(), recent_files.end(), path), recent_files.end());
    recent_files.insert(recent_files.begin(), path);
    if (recent_files.size() > kMaxRecent) recent_files.resize(kMaxRecent);
}

std::filesystem::path settingsPath() {
    if (const char* xdg = std::getenv("XDG_CONFIG_HOME"); xdg && *xdg) {
        return std::filesystem::path(xdg) / "facsimile" / "settings.json";
    }
    const char* home = std::getenv("HOME");
    return std::filesystem::path(home && *home ? home : ".") / ".config" / "facsimile" / "settings.json";
}

std::string settingsToJson(const Settings& s) {
    json j;
    j["format"] = kFormat;
    j["version"] = kVersion;
    j["layout"] = {{"left_width", s.layout.left_width},
                   {"right_width", s.layout.right_width},
                   {"bottom_height", s.layout.bottom_height}};
    j["panels"] = json::object();
    for (const auto& [title, p] : s.panels) {
        j["panels"][title] = {{"zone", std::string(zoneName(p.zone))}, {"visible", p.visible}, {"floating", p.floating}};
    }
    j["window"] = {{"width", s.window_width}, {"height", s.window_height}};
    j["ui_scale"] = s.ui_scale;
    j["render"] = {{"wireframe", s.wireframe}, {"muscle_overlay", s.muscle_overlay}, {"heat_map", s.heat_map}};
    j["symmetry_lock"] = s.symmetry_lock;
    j["recent_files"] = s.recent_files;
    return j.dump(2) + "\n";
}

Settings settingsFromJson(const std::string& text) {
    json j;
    try {
        j = json::parse(text);
    } catch (const json::parse_error& e) {
        throw std::runtime_error("not valid JSON at byte " + std::to_string(e.byte));
    }
    if (!j.is_object()) throw std::runtime_error("the top level must be an object");
    if (j.value("format", std::string()) != kFormat) throw std::runtime_error("format: must be \"facsimile.settings\"");
    if (!j.contains("version") || !j["version"].is_number_integer()) throw std::runtime_error("version: is missing");
    if (j["version"].get<int>() > kVersion) throw std::runtime_error("version: written by a newer facsimile");
    Settings s;
    if (j.contains("layout")) {
        const json& l = j["layout"];
        if (!l.is_object()) throw std::runtime_error("layout: must be an object");
        readIf(l, "left_width", s.layout.left_width, "layout.");
        readIf(l, "right_width", s.layout.right_width, "layout.");
        readIf(l, "bottom_height", s.layout.bottom_height, "layout.");
    }
    if (j.contains("panels")) {
        if (!j["panels"].is_object()) throw std::runtime_error("panels: must be an object");
        for (auto it = j["panels"].begin(); it != j["panels"].end(); ++it) {
            std::string path = "panels." + it.key() + ".";
            if (!it.value().is_object()) throw std::runtime_error(path + ": must be an object");
            PanelPlacement p;
            std::string zone = "left";
            readIf(it.value(), "zone", zone, path);
            p.zone = zoneFromName(zone, path + "zone");
            readIf(it.value(), "visible", p.visible, path);
            readIf(it.value(), "floating", p.floating, path);
            s.panels[it.key()] = p;
        }
    }
    if (j.contains("window")) {
        readIf(j["window"], "width", s.window_width, "window.");
        readIf(j["window"], "height", s.window_height, "window.");
        s.window_width = std::clamp(s.window_width, 640, 16384);
        s.window_height = std::clamp(s.window_height, 480, 16384);
    }
    readIf(j, "ui_scale", s.ui_scale, "");
    if (s.ui_scale != 0.0f) s.ui_scale = std::clamp(s.ui_scale, 0.5f, 4.0f);
    if (j.contains("render")) {
        readIf(j["render"], "wireframe", s.wireframe, "render.");
        readIf(j["render"], "muscle_overlay", s.muscle_overlay, "render.");
        readIf(j["render"], "heat_map", s.heat_map, "render.");
    }
    readIf(j, "symmetry_lock", s.symmetry_lock, "");
    readIf(j, "recent_files", s.recent_files, "");
    if (s.recent_files.size() > Settings::kMaxRecent) s.recent_files.resize(Settings::kMaxRecent);
    return s;
}

LoadedSettings loadSettings(const std::filesystem::path& path) {
    LoadedSettings loaded;
    std::ifstream in(path);
    if (!in) return loaded;
    std::stringstream text;
    text << in.rdbuf();
    try {
        loaded.settings = settingsFromJson(text.str());
    } catch (const std::exception& e) {
        loaded.problem = path.string() + ": " + e.what() + "; using the default settings";
    }
    return loaded;
}

void saveSettings(const std::filesystem::path& path, const Settings& settings) {
    std::error_code error;
    std::filesystem::create_directories(path.parent_path(), error);
    if (error) throw std::runtime_error(path.parent_path().string() + ": cannot create the folder: " + error.message());
    facs::writeFileAtomically(path, settingsToJson(settings));
}

}  // namespace facsimile::ui
