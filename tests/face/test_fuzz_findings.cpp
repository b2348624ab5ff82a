// Rig files the fuzzer (tests/fuzz/fuzz_rig.cpp, docs/reliability.md) found to crash the loader
// or to load into a rig that breaks its promises; each is now refused, naming the file and field.

#include <doctest/doctest.h>

#include <string>

#include "face/rig.hpp"

using namespace facsimile::face;

namespace {

std::string rigError(const std::string& text) {
    try {
        Rig::parse(text, "rig.json");
    } catch (const RigError& error) {
        return error.what();
    }
    FAIL("expected a RigError");
    return {};
}

std::string rigWith(const std::string& channel, const std::string& extra = "") {
    return R"({"format": "facsimile.rig", "version": 1, )" + extra + R"("channels": [)" + channel +
           "]}";
}

std::string linear(const std::string& range, const std::string& head,
                   const std::string& strength = "1") {
    return R"({"name": "Zyg", "kind": "linear", "range": )" + range + R"(, "head": )" + head +
           R"(, "tail": [0, 0, 0], "fall_start": 1, "fall_end": 2, "zone_degrees": 30,
              "strength": )" +
           strength + "}";
}

}  // namespace

TEST_CASE("a number too large for a double is a JSON error naming the file") {
    // Found by fuzz_rig: nlohmann reports "1e400" as out_of_range, which escaped Rig::parse.
    CHECK(rigError("1e400").find("rig.json: not valid JSON: ") == 0);
    CHECK(rigError(rigWith(linear("[0, 1e400]", "[1, 0, 0]"))).find("rig.json: not valid JSON") ==
          0);
}

TEST_CASE("numbers a float cannot hold are refused, not converted") {
    // A double beyond a float's range made the float conversion undefined behaviour.
    CHECK(rigError(rigWith(linear("[-1e300, 1]", "[1, 0, 0]"))) ==
          "rig.json: channels.Zyg.range: must be [min, max]");
    CHECK(rigError(rigWith(linear("[0, 1]", "[1e300, 0, 0]"))) ==
          "rig.json: channels.Zyg.head: 1e+300 is too large");
    CHECK(rigError(rigWith(linear("[0, 1]", "[1, 0, 0]", "1e39"))) ==
          "rig.json: channels.Zyg.strength: 1e+39 is too large");
}

TEST_CASE("vertex indices and versions beyond an int are refused") {
    CHECK(rigError(
              rigWith(linear("[0, 1]", "[1, 0, 0]"), R"("landmarks": {"nose": 4294967296}, )")) ==
          "rig.json: landmarks.nose: must be a vertex index (a whole number >= 0) or a list of them");
    CHECK(rigError(
              R"({"format": "facsimile.rig", "version": 18446744073709551615, "channels": [1]})") ==
          "rig.json: version: 18446744073709551615 was written by a newer facsimile (this one "
          "reads up to 1)");
    CHECK(rigError(R"({"format": "facsimile.rig", "version": 0, "channels": [1]})") ==
          "rig.json: version: 0 is not a valid version");
}

TEST_CASE("a sphincter whose normal lies along its major axis is refused") {
    // Its frame cannot be made orthonormal: normalising the zero vector gave NaN geometry.
    const std::string sphincter =
        R"({"name": "Oris", "kind": "sphincter", "range": [0, 1], "mode": "mouth",
            "centre": [0, 0, 0], "major_axis": [1, 0, 0], "normal": [2, 0, 0], "semi_major": 2,
            "semi_minor": 1, "depth": 1, "strength": 0.5})";
    CHECK(rigError(rigWith(sphincter)) ==
          "rig.json: channels.Oris.normal: must not be parallel to major_axis");
}
