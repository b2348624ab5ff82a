#include <doctest/doctest.h>

#include <filesystem>
#include <string>

#include "facs/catalogue.hpp"

using namespace facsimile::facs;

namespace facs_test {
std::filesystem::path dataDir();
}

namespace {

std::string catalogueError(const std::string& text) {
    try {
        AuCatalogue::parse(text, "cat.json");
    } catch (const CatalogueError& error) {
        return error.what();
    }
    FAIL("expected a CatalogueError");
    return {};
}

/// A catalogue text listing every code with a made-up name, with `extra` spliced into units.
std::string minimalCatalogue(const std::string& extra = "", int skip = 0) {
    std::string units;
    for (int au : allFacsCodes()) {
        if (au == skip) continue;
        if (!units.empty()) units += ",";
        units += "\"" + std::to_string(au) + "\": {\"name\": \"Action " + std::to_string(au) +
                 "\", \"group\": \"lower face\"}";
    }
    return R"({"format": "facsimile.au-catalogue", "version": 1, "units": {)" + units + extra +
           "}}";
}

}  // namespace

TEST_CASE("the shipped catalogue lists every FACS code with its name") {
    const AuCatalogue catalogue =
        AuCatalogue::load(facs_test::dataDir() / "facs/au_catalogue.json");
    REQUIRE(catalogue.entries().size() == allFacsCodes().size());
    for (int au : allFacsCodes()) {
        CAPTURE(au);
        REQUIRE(catalogue.find(au) != nullptr);
        CHECK_FALSE(catalogue.find(au)->name.empty());
    }
    for (int au : {3, 40, 47, 48, 49, 50, 59, 60}) CHECK(catalogue.find(au) == nullptr);

    const std::pair<int, const char*> names[] = {{1, "Inner Brow Raiser"},
                                                 {2, "Outer Brow Raiser"},
                                                 {4, "Brow Lowerer"},
                                                 {5, "Upper Lid Raiser"},
                                                 {6, "Cheek Raiser"},
                                                 {7, "Lid Tightener"},
                                                 {8, "Lips Toward Each Other"},
                                                 {9, "Nose Wrinkler"},
                                                 {10, "Upper Lip Raiser"},
                                                 {11, "Nasolabial Deepener"},
                                                 {12, "Lip Corner Puller"},
                                                 {13, "Cheek Puffer"},
                                                 {14, "Dimpler"},
                                                 {15, "Lip Corner Depressor"},
                                                 {16, "Lower Lip Depressor"},
                                                 {17, "Chin Raiser"},
                                                 {18, "Lip Puckerer"},
                                                 {19, "Tongue Show"},
                                                 {20, "Lip Stretcher"},
                                                 {21, "Neck Tightener"},
                                                 {22, "Lip Funneler"},
                                                 {23, "Lip Tightener"},
                                                 {24, "Lip Pressor"},
                                                 {25, "Lips Part"},
                                                 {26, "Jaw Drop"},
                                                 {27, "Mouth Stretch"},
                                                 {28, "Lip Suck"},
                                                 {29, "Jaw Thrust"},
                                                 {30, "Jaw Sideways"},
                                                 {31, "Jaw Clencher"},
                                                 {32, "Lip Bite"},
                                                 {33, "Cheek Blow"},
                                                 {34, "Cheek Puff"},
                                                 {35, "Cheek Suck"},
                                                 {36, "Tongue Bulge"},
                                                 {37, "Lip Wipe"},
                                                 {38, "Nostril Dilator"},
                                                 {39, "Nostril Compressor"},
                                                 {41, "Lid Droop"},
                                                 {42, "Slit"},
                                                 {43, "Eyes Closed"},
                                                 {44, "Squint"},
                                                 {45, "Blink"},
                                                 {46, "Wink"},
                                                 {51, "Head Turn Left"},
                                                 {52, "Head Turn Right"},
                                                 {53, "Head Up"},
                                                 {54, "Head Down"},
                                                 {55, "Head Tilt Left"},
                                                 {56, "Head Tilt Right"},
                                                 {57, "Head Forward"},
                                                 {58, "Head Back"},
                                                 {61, "Eyes Turn Left"},
                                                 {62, "Eyes Turn Right"},
                                                 {63, "Eyes Up"},
                                                 {64, "Eyes Down"}};
    for (const auto& [au, name] : names) {
        const int code = au;  // clang 14 cannot capture a structured binding
        CAPTURE(code);
        CHECK(catalogue.find(au)->name == name);
    }
    CHECK(catalogue.find(12)->muscles == "Zygomaticus major");
    CHECK(catalogue.find(13)->note.find("Sharp Lip Puller") != std::string::npos);
    CHECK(catalogue.find(51)->group == "head position");
    CHECK(catalogue.find(63)->group == "eye position");
    CHECK(catalogue.nameOf(AuKey({1, 4})) == "Inner Brow Raiser + Brow Lowerer");
}

TEST_CASE("catalogue errors name the file and the field") {
    CHECK_NOTHROW(AuCatalogue::parse(minimalCatalogue(), "cat.json"));
    CHECK(catalogueError(minimalCatalogue(R"(, "3": {"name": "x", "group": "lower face"})")) ==
          "cat.json: units.\"3\": AU 3 is not a FACS code");
    CHECK(catalogueError(minimalCatalogue("", 27)) == "cat.json: units: AU 27 is missing");
    CHECK(catalogueError(minimalCatalogue(R"(, "1+2": {"name": "x", "group": "lower face"})")) ==
          "cat.json: units.\"1+2\": the catalogue lists single AUs, not combinations");

    std::string bad_group = minimalCatalogue();
    bad_group.replace(bad_group.find("lower face"), 10, "face");
    CHECK(catalogueError(bad_group).find("cat.json: units.\"1\".group: \"face\" is not one of") ==
          0);

    std::string no_name = minimalCatalogue();
    no_name.replace(no_name.find("\"Action 1\""), 10, "\"\"");
    CHECK(catalogueError(no_name) == "cat.json: units.\"1\".name: missing or empty");

    CHECK(catalogueError(R"({"format": "facsimile.au-library", "version": 1, "units": {}})") ==
          "cat.json: format: \"facsimile.au-library\" is not \"facsimile.au-catalogue\"");
    CHECK(catalogueError("{\"format\": \"facsimile.au-catalogue\", \"version\": 1, \"units\": {")
              .find("cat.json: invalid JSON at byte ") == 0);
    CHECK_THROWS_WITH_AS(AuCatalogue::load("/nonexistent/cat.json"),
                         "/nonexistent/cat.json: cannot open: No such file or directory",
                         CatalogueError);
}
