// Bad rig and mesh files get a message naming the file and the field, never a crash.

#include <string>

#include <doctest/doctest.h>

#include "face/mesh.hpp"
#include "face/rig.hpp"

using namespace facsimile::face;

namespace {

std::string rigWithChannel(const std::string& channel) {
    return R"({"format": "facsimile.rig", "version": 1, "channels": [)" + channel + "]}";
}

const std::string kGoodLinear =
    R"({"name": "Left_Zygomatic_Major", "kind": "linear", "range": [0, 2], "head": [1, 0, 0],
        "tail": [0, 0, 0], "fall_start": 1, "fall_end": 2, "zone_degrees": 30, "strength": 1})";

}  // namespace

TEST_CASE("a minimal rig parses") {
    Rig rig = Rig::parse(rigWithChannel(kGoodLinear), "test.json");
    REQUIRE(rig.channelCount() == 1);
    CHECK(rig.channel(0).linear.strength == 1.0f);
    CHECK(rig.channelIndex("Left_Zygomatic_Major") == 0u);
    CHECK_FALSE(rig.channelIndex("Jaw"));
}

TEST_CASE("bad rig JSON names the file and the field") {
    struct Case {
        std::string text;
        std::string expected;
    };
    std::string linear = kGoodLinear;
    auto replace = [&](const std::string& from, const std::string& to) {
        std::string s = linear;
        s.replace(s.find(from), from.size(), to);
        return rigWithChannel(s);
    };
    Case cases[] = {
        {"{\"format\": \"facsimile.rig\", \"version\": 1, \"chan", "not valid JSON at byte"},
        {R"({"format": "something", "version": 1, "channels": []})", "format: must be \"facsimile.rig\""},
        {R"({"format": "facsimile.rig", "version": 7, "channels": [1]})", "written by a newer facsimile"},
        {R"({"format": "facsimile.rig", "version": 1})", "channels: is missing"},
        {replace("\"kind\": \"linear\"", "\"kind\": \"spring\""), "channels.Left_Zygomatic_Major.kind: 'spring'"},
        {replace("\"fall_end\": 2", "\"fall_end\": \"far\""), "channels.Left_Zygomatic_Major.fall_end: must be a number"},
        {replace("\"fall_end\": 2", "\"fall_end\": 0.5"), "fall_end: must be greater than fall_start"},
        {replace("\"head\": [1, 0, 0]", "\"head\": [1, 0]"), "head: must be an array of 3 numbers"},
        {replace("\"range\": [0, 2]", "\"range\": [1, 2]"), "range: must contain 0"},
        {replace("\"strength\": 1", "\"strength\": -1"), "strength: must be greater than 0"},
        {replace("\"zone_degrees\": 30", "\"zone_degrees\": 120"), "zone_degrees: must be less than 90"},
        {replace(", \"strength\": 1", ""), "channels.Left_Zygomatic_Major.strength: is missing"},
        {rigWithChannel(kGoodLinear + "," + kGoodLinear), "channels.Left_Zygomatic_Major: the name is used twice"},
    };
    for (const auto& c : cases) {
        CAPTURE(c.text);
        CHECK_THROWS_WITH_AS(Rig::parse(c.text, "bad_rig.json"), doctest::Contains(c.expected.c_str()), RigError);
        CHECK_THROWS_WITH_AS(Rig::parse(c.text, "bad_rig.json"), doctest::Contains("bad_rig.json: "), RigError);
    }
}

TEST_CASE("a missing rig file is reported by name") {
    CHECK_THROWS_WITH_AS(Rig::load("/nonexistent/rig.json"), doctest::Contains("/nonexistent/rig.json"), RigError);
}

TEST_CASE("bad mesh files name the file and the line") {
    CHECK_THROWS_WITH_AS(Mesh::parseObj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", "m.obj"),
                         doctest::Contains("m.obj:4: vertex 4 does not exist"), MeshError);
    CHECK_THROWS_WITH_AS(Mesh::parseObj("v 0 zero 0\n", "m.obj"), doctest::Contains("m.obj:1: 'zero'"), MeshError);
    CHECK_THROWS_WITH_AS(Mesh::parseObj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 1\nf 1 2 3\n", "m.obj"),
                         doctest::Contains("vertex 4 is used by no triangle"), MeshError);
    CHECK_THROWS_WITH_AS(Mesh::parseObj("", "m.obj"), doctest::Contains("no vertices"), MeshError);
    CHECK_THROWS_WITH_AS(Mesh::parseObj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3 4\n", "m.obj"),
                         doctest::Contains("only triangles"), MeshError);
}

TEST_CASE("a mesh with groups and colours parses") {
    Mesh mesh = Mesh::parseObj("v 0 0 0 1 0 0\nv 1 0 0 0 1 0\nv 0 1 0 0 0 1\nvt 0.5 0.5\ng skin\nf 1/1 2/1 3/1\n", "m.obj");
    CHECK(mesh.vertexCount() == 3);
    CHECK(mesh.colours[1].y == 1.0f);
    CHECK(mesh.uvs[0].x == 0.5f);
    CHECK(mesh.parts.at(0).name == "skin");
}
