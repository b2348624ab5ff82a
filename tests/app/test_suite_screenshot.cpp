// The whole suite in its default layout, under Xvfb: it opens, draws, saves a screenshot, and the
// screenshot shows the face in the middle with panels around it; its saved settings.

#include <cstdlib>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <string>

#include <doctest/doctest.h>
#include <nlohmann/json.hpp>

#include "render/image_io.hpp"

namespace {

struct Pixel {
    int r, g, b;
};

Pixel at(const facsimile::render::Image& image, int x, int y) {
    const auto* p = &image.rgba[(static_cast<std::size_t>(y) * image.width + x) * 4];
    return {p[0], p[1], p[2]};
}

double fraction(const facsimile::render::Image& image, int x0, int y0, int x1, int y1, bool (*test)(Pixel)) {
    int hits = 0, total = 0;
    for (int y = y0; y < y1; y += 2) {
        for (int x = x0; x < x1; x += 2) {
            hits += test(at(image, x, y));
            ++total;
        }
    }
    return total ? static_cast<double>(hits) / total : 0.0;
}

bool skin(Pixel p) { return p.r > 150 && p.r > p.b + 30 && p.g > 90; }
bool panelText(Pixel p) { return p.r > 170 && p.g > 170 && p.b > 170; }

}  // namespace

TEST_CASE("the suite in its default layout: face in the middle, panels around it") {
    auto dir = std::filesystem::temp_directory_path() / ("facsimile-suite-shot-" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir / "config");
    auto shot = dir / "suite.png";
    std::string command = "XDG_CONFIG_HOME='" + (dir / "config").string() + "' '" FACSIMILE_EXE
                          "' --expression happiness --quit-after-frames 5 --screenshot '" + shot.string() + "'";
    REQUIRE(std::system(command.c_str()) == 0);
    auto image = facsimile::render::readPng(shot);
    REQUIRE(image.width >= 800);
    REQUIRE(image.height >= 600);
    int w = image.width, h = image.height;
    // The viewport in the middle shows the face: mostly skin around its centre.
    CHECK(fraction(image, w * 2 / 5, h / 4, w * 3 / 5, h / 2, skin) > 0.6);
    // The zones at the sides and bottom are panels, with text on them, and no skin.
    CHECK(fraction(image, 0, h / 10, w / 5, h * 9 / 10, skin) < 0.01);
    CHECK(fraction(image, 0, h / 10, w / 5, h * 9 / 10, panelText) > 0.005);
    CHECK(fraction(image, w * 4 / 5, h / 10, w, h / 2, panelText) > 0.002);
    CHECK(fraction(image, w / 4, h * 3 / 4, w * 3 / 4, h * 19 / 20, panelText) > 0.002);
    // The settings were saved in the given configuration folder, not the working directory.
    CHECK(std::filesystem::exists(dir / "config" / "facsimile" / "settings.json"));
    std::filesystem::remove_all(dir);
}

TEST_CASE("a demo source given by a relative path is saved by its full path") {
    auto dir = std::filesystem::temp_directory_path() /
               ("facsimile-suite-source-" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir / "config");
    std::ofstream(dir / "talk.txt") << "happiness\nsadness\n";
    std::string command =
        "cd '" + dir.string() + "' && XDG_CONFIG_HOME='" + (dir / "config").string() +
        "' '" FACSIMILE_EXE "' --stream --stream-source talk.txt --quit-after-frames 5";
    REQUIRE(std::system(command.c_str()) == 0);
    std::ifstream settings(dir / "config" / "facsimile" / "settings.json");
    REQUIRE(settings);
    const auto saved = nlohmann::json::parse(settings);
    const std::filesystem::path source = saved.at("network").at("demo_source").get<std::string>();
    CHECK(source.is_absolute());
    CHECK(std::filesystem::equivalent(source, dir / "talk.txt"));
    std::filesystem::remove_all(dir);
}
