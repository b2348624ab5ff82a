// settings.json files the fuzzer (tests/fuzz/fuzz_settings.cpp, docs/reliability.md) found to
// escape the loader's errors or to overflow while converting; each is now reported or clamped.

#include <doctest/doctest.h>

#include <string>

#include "ui/settings.hpp"

using namespace facsimile::ui;

namespace {

std::string settingsError(const std::string& text) {
    try {
        settingsFromJson(text);
    } catch (const std::runtime_error& error) {
        return error.what();
    }
    FAIL("expected the settings to be refused");
    return {};
}

Settings withFields(const std::string& fields) {
    return settingsFromJson(R"({"format": "facsimile.settings", "version": 1, )" + fields + "}");
}

}  // namespace

TEST_CASE("a format that is not a string is refused by name, not by a JSON type error") {
    // Found by fuzz_settings: j.value("format", "") threw nlohmann::type_error 302, which is no
    // std::runtime_error and carried no field name.
    CHECK(settingsError(R"({"format": 5511})") == "format: must be \"facsimile.settings\"");
}

TEST_CASE("a number too large for a double is reported as invalid JSON") {
    // Found by fuzz_settings: "1e400" is nlohmann's out_of_range, not a parse_error.
    CHECK(settingsError("1e3080").find("not valid JSON: ") == 0);
}

TEST_CASE("numbers beyond an int or a float are clamped before they are converted") {
    // Converting 1e300 to int or float is undefined behaviour; the loader clamps as a double.
    const Settings big = withFields(
        R"("window": {"width": 1e300, "height": -1e300}, "ui_scale": 1e300,
           "layout": {"left_width": 1e300, "right_width": -5, "bottom_height": 250.5})");
    CHECK(big.window_width == 16384);
    CHECK(big.window_height == 480);
    CHECK(big.ui_scale == 4.0f);
    CHECK(big.layout.left_width == 16384.0f);
    CHECK(big.layout.right_width == 0.0f);
    CHECK(big.layout.bottom_height == 250.5f);
    CHECK(withFields(R"("ui_scale": -2)").ui_scale == 0.5f);
    CHECK(settingsFromJson(settingsToJson(big)) == big);
}

TEST_CASE("every settings field that is wrong is named") {
    CHECK(settingsError(R"({"format": "facsimile.settings", "version": "1"})") ==
          "version: must be a whole number");
    CHECK(
        settingsError(R"({"format": "facsimile.settings", "version": 18446744073709551615})") ==
        "version 18446744073709551615 was written by a newer facsimile (this one reads version 1)");
    CHECK(settingsError(R"({"format": "facsimile.settings", "version": 0})") ==
          "version: 0 is not a valid version");
    CHECK_THROWS_WITH(withFields(R"("window": 5)"), "window: must be an object");
    CHECK_THROWS_WITH(withFields(R"("window": {"width": "wide"})"),
                      "window.width: must be a number");
    CHECK_THROWS_WITH(withFields(R"("panels": {"Muscles": 3})"),
                      "panels.Muscles: must be an object");
    CHECK_THROWS_WITH(withFields(R"("panels": {"Muscles": {"visible": 1}})"),
                      "panels.Muscles.visible: has the wrong type");
    CHECK_THROWS_WITH(withFields(R"("recent_files": [1, 2])"), "recent_files: has the wrong type");
}
