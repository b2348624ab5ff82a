// The whole head: the rig placed from named landmarks, the head following the face at the
// seam, and the wrinkle layers' weights.

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <map>
#include <string>
#include <utility>

#include "face/deform.hpp"
#include "face/face_model.hpp"
#include "face_fixture.hpp"

using namespace facsimile;

namespace {

const face::Channel& channelNamed(const face::Rig& rig, const std::string& name) {
    auto index = rig.channelIndex(name);
    REQUIRE_MESSAGE(index, "no channel " << name);
    return rig.channel(*index);
}

glm::vec3 landmarkPosition(const face::Rig& rig, const face::Mesh& mesh, const std::string& name) {
    const auto& sets = rig.landmarkVertices();
    auto it = sets.find(name);
    REQUIRE_MESSAGE(it != sets.end(), "no landmark " << name);
    glm::vec3 sum{0.0f};
    for (int v : it->second) sum += mesh.positions[static_cast<std::size_t>(v)];
    return sum / static_cast<float>(it->second.size());
}

// Every activation at the top of its range, one channel at a time, and all of them together.
std::vector<std::vector<float>> extremePoses(const face::Rig& rig) {
    std::vector<std::vector<float>> poses;
    std::vector<float> all(rig.channelCount(), 0.0f);
    for (std::size_t c = 0; c < rig.channelCount(); ++c) {
        std::vector<float> one(rig.channelCount(), 0.0f);
        one[c] = rig.channel(c).max_value;
        all[c] = rig.channel(c).max_value * 0.5f;
        poses.push_back(one);
    }
    poses.push_back(all);
    return poses;
}

}  // namespace

TEST_CASE("the shipped rig is placed on the head from its landmark file") {
    const auto& model = test::shippedFace();
    CHECK(model.rig.placed());
    CHECK(model.rig.landmarkFile() == "head.landmarks.json");
    CHECK(model.rig.placementScale() == doctest::Approx(1.0f).epsilon(1e-4));
    std::size_t attached = 0;
    for (const auto& c : model.rig.channels()) {
        for (const auto& attachment : c.attachments) {
            // Not a structured binding: clang 14 cannot capture one in CAPTURE's lambda.
            const auto& field = attachment.first;
            const auto& at = attachment.second;
            CAPTURE(c.name);
            CAPTURE(field);
            const glm::vec3 expected =
                landmarkPosition(model.rig, model.mesh, at.landmark) + at.offset;
            glm::vec3 placed{};
            if (field == "tail") placed = c.linear.tail;
            if (field == "head") placed = c.linear.head;
            if (field == "centre") placed = c.sphincter.centre;
            if (field == "slit_start") placed = c.sphincter.slit_start;
            if (field == "slit_end") placed = c.sphincter.slit_end;
            if (field == "origin") placed = c.sheet.origin;
            if (field == "edge") placed = c.sheet.edge;
            if (field == "pivot") placed = c.jaw.pivot;
            CHECK(glm::distance(placed, expected) < 1e-3f);
            ++attached;
        }
    }
    // Every channel has at least one point given by landmark: nothing is typed in coordinates.
    CHECK(attached >= model.rig.channelCount());
    const auto& jaw = channelNamed(model.rig, "Jaw").jaw;
    CHECK(jaw.follow_vertices == model.rig.landmarkVertices().at("lower_lip_rings"));
    CHECK(jaw.mouth_line_x.size() == 6);
}

TEST_CASE("another head that supplies the landmarks is rigged without retyping a coordinate") {
    const auto& shipped = test::shippedFace();
    // The same head 20% larger, higher and further forward (the rig's frame keeps the midline at
    // x = 0): its landmark file would name the same vertices.
    face::Mesh larger = shipped.mesh;
    const glm::vec3 moved{0.0f, -2.0f, 1.5f};
    for (auto& p : larger.positions) p = p * 1.2f + moved;
    face::Rig rig = face::Rig::load(std::string(FACSIMILE_TEST_DATA_DIR) + "/face/rig.json");
    CHECK_FALSE(rig.placed());
    rig.place(larger);
    CHECK(rig.placed());
    CHECK(rig.placementScale() == doctest::Approx(1.2f).epsilon(1e-3));
    for (const char* name : {"Left_Zygomatic_Major", "Right_Frontalis_Inner", "Left_Risorius"}) {
        CAPTURE(name);
        const auto& a = channelNamed(shipped.rig, name).linear;
        const auto& b = channelNamed(rig, name).linear;
        CHECK(glm::distance(b.tail, a.tail * 1.2f + moved) < 2e-3f);
        CHECK(glm::distance(b.head, a.head * 1.2f + moved) < 2e-3f);
        CHECK(b.fall_end == doctest::Approx(a.fall_end * 1.2f).epsilon(1e-3));
        CHECK(b.strength == doctest::Approx(a.strength * 1.2f).epsilon(1e-3));
    }
    // And it deforms the same way, 1.2 times as far.
    face::RigInfluence influence = face::RigInfluence::build(rig, larger);
    const auto activations =
        face::activationsByName(rig, {{"Left_Zygomatic_Major", 1.5f}, {"Jaw", 0.6f}});
    std::vector<glm::vec3> a(shipped.mesh.vertexCount()), b(larger.vertexCount()), na, nb;
    face::DeformJob{&shipped.mesh, &shipped.rig, &shipped.influence, activations, a, na}.run();
    face::DeformJob{&larger, &rig, &influence, activations, b, nb}.run();
    float worst = 0.0f;
    std::size_t worst_vertex = 0;
    for (std::size_t v = 0; v < a.size(); ++v) {
        const float off = glm::distance(b[v], a[v] * 1.2f + moved);
        if (off > worst) {
            worst = off;
            worst_vertex = v;
        }
    }
    INFO("worst at vertex " << worst_vertex << " of part "
                            << larger.parts[larger.vertex_part[worst_vertex]].name);
    CHECK(worst < 5e-3f);
}

TEST_CASE("a landmark the rig needs and the mesh's file lacks is named") {
    face::Rig rig = face::Rig::parse(R"({"format": "facsimile.rig", "version": 1,
        "landmarks": {"chin": 0},
        "channels": [{"name": "M", "kind": "linear", "range": [0, 1],
          "tail": {"landmark": "cheekbone_left", "offset": [0, 0, -1]},
          "head": {"landmark": "chin"}, "fall_start": 1, "fall_end": 2, "zone_degrees": 20,
          "strength": 0.3}]})",
                                     "rig.json");
    CHECK_FALSE(rig.placed());
    face::Mesh mesh = test::shippedFace().mesh;
    CHECK_THROWS_WITH_AS(face::RigInfluence::build(rig, mesh), doctest::Contains("not been placed"),
                         face::RigError);
    CHECK_THROWS_WITH_AS(rig.place(mesh),
                         doctest::Contains("channels.M.tail: no landmark named 'cheekbone_left'"),
                         face::RigError);
}

TEST_CASE("the head follows the face at the seam, so no triangle tears at any extreme") {
    const auto& model = test::shippedFace();
    REQUIRE(model.mesh.partIndex("head"));
    REQUIRE(model.mesh.partIndex("hair"));
    CHECK(model.influence.followers().size() > 200);
    const std::size_t head = *model.mesh.partIndex("head");
    std::vector<glm::vec3> positions, normals;
    float worst_stretch = 0.0f;
    for (const auto& pose : extremePoses(model.rig)) {
        model.deform(pose, positions, normals);
        for (std::uint32_t t : model.mesh.parts[head].triangles) {
            const glm::uvec3 tri = model.mesh.triangles[t];
            for (int e = 0; e < 3; ++e) {
                const std::uint32_t a = tri[e], b = tri[(e + 1) % 3];
                const float rest = glm::distance(model.mesh.positions[a], model.mesh.positions[b]);
                const float now = glm::distance(positions[a], positions[b]);
                worst_stretch = std::max(worst_stretch, now / std::max(rest, 1e-3f));
            }
        }
    }
    INFO("worst edge stretch on the head " << worst_stretch);
    CHECK(worst_stretch < 3.0f);
}

TEST_CASE("the hairline is a smooth curve, not the zigzag of the shell's triangles") {
    // The cap's open edge, in its triangles' winding: each boundary edge's start -> end.
    const auto& mesh = test::shippedFace().mesh;
    REQUIRE(mesh.partIndex("hair"));
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
    const auto& hair = mesh.parts[*mesh.partIndex("hair")].triangles;
    for (std::uint32_t t : hair)
        for (int e = 0; e < 3; ++e) {
            const std::uint32_t a = mesh.triangles[t][e], b = mesh.triangles[t][(e + 1) % 3];
            ++uses[{std::min(a, b), std::max(a, b)}];
        }
    std::map<std::uint32_t, std::uint32_t> next;
    for (std::uint32_t t : hair)
        for (int e = 0; e < 3; ++e) {
            const std::uint32_t a = mesh.triangles[t][e], b = mesh.triangles[t][(e + 1) % 3];
            if (uses[{std::min(a, b), std::max(a, b)}] == 1) next[a] = b;
        }
    REQUIRE(next.size() > 100);
    // Over the forehead and temples (the sideburns' corners are square by design), the line turns
    // by little at each vertex and has a vertex every few millimetres.
    float worst_turn = 0.0f, longest_edge = 0.0f;
    std::size_t front_vertices = 0;
    for (const auto& [v, after] : next) {
        const glm::vec3 p = mesh.positions[v];
        if (std::abs(p.x) > 6.5f || p.z < 0.0f) continue;
        const auto before = std::find_if(next.begin(), next.end(),
                                         [&](const auto& edge) { return edge.second == v; });
        REQUIRE(before != next.end());
        const glm::vec3 in = p - mesh.positions[before->first];
        const glm::vec3 out = mesh.positions[after] - p;
        const float cosine = glm::dot(in, out) / (glm::length(in) * glm::length(out));
        worst_turn = std::max(worst_turn, std::acos(std::clamp(cosine, -1.0f, 1.0f)) * 57.29578f);
        longest_edge = std::max(longest_edge, glm::length(out));
        ++front_vertices;
    }
    INFO("front hairline: " << front_vertices << " vertices, worst turn " << worst_turn
                            << " degrees, longest edge " << longest_edge << " cm");
    CHECK(front_vertices > 60);
    CHECK(worst_turn < 25.0f);
    CHECK(longest_edge < 0.6f);
}

TEST_CASE("the neck and the back of the head stay put while the jaw opens") {
    const auto& model = test::shippedFace();
    std::vector<glm::vec3> positions, normals;
    model.deform(face::activationsByName(model.rig, {{"Jaw", 1.0f}}), positions, normals);
    float lowest = 1e9f;
    for (const auto& p : model.mesh.positions) lowest = std::min(lowest, p.y);
    std::size_t collar = 0;
    for (std::size_t v = 0; v < positions.size(); ++v) {
        const glm::vec3& rest = model.mesh.positions[v];
        if (rest.y < lowest + 1.0f || rest.z < -12.0f) {
            CHECK(glm::distance(positions[v], rest) < 1e-5f);
            ++collar;
        }
    }
    CHECK(collar > 20);
    // ... and the chin drops the head's skin under it along with it.
    const glm::vec3 chin_rest = test::rest("chin");
    const glm::vec3 chin = positions[static_cast<std::size_t>(model.rig.landmark("chin"))];
    CHECK(chin_rest.y - chin.y > 2.0f);
}

TEST_CASE("the tongue lies behind the lower teeth, so an open mouth shows teeth, not tongue") {
    const auto& mesh = test::shippedFace().mesh;
    const auto frontOf = [&](const char* part) {
        const auto index = mesh.partIndex(part);
        REQUIRE_MESSAGE(index, "no part " << part);
        float front = -1e9f;
        for (std::size_t v = 0; v < mesh.vertexCount(); ++v)
            if (mesh.vertex_part[v] == *index) front = std::max(front, mesh.positions[v].z);
        return front;
    };
    CHECK(frontOf("tongue") < frontOf("teeth_lower") - 0.2f);
}

TEST_CASE("wrinkle layers weigh the muscles that make them, on each side separately") {
    const auto& rig = test::shippedFace().rig;
    REQUIRE(rig.wrinkles().layers.size() == 8);
    const std::vector<float> rest =
        rig.wrinkleWeights(std::vector<float>(rig.channelCount(), 0.0f));
    CHECK(std::all_of(rest.begin(), rest.end(), [](float w) { return w == 0.0f; }));
    const auto weights =
        rig.wrinkleWeights(face::activationsByName(rig, {{"Left_Frontalis_Inner", 2.0f}}));
    // layer 0 is the forehead's centre: left half only
    CHECK(weights[0] > 0.5f);
    CHECK(weights[1] == 0.0f);
    CHECK(weights[0] <= 1.0f);
    const auto chin = rig.wrinkleWeights(face::activationsByName(rig, {{"Mentalis", 2.0f}}));
    for (std::size_t i = 0; i < rig.wrinkles().layers.size(); ++i) {
        CAPTURE(rig.wrinkles().layers[i].name);
        const bool is_chin = rig.wrinkles().layers[i].name.find("chin") != std::string::npos;
        CHECK((chin[2 * i] > 0.0f) == is_chin);
        CHECK(chin[2 * i] == chin[2 * i + 1]);  // one channel for both halves
    }
    CHECK_THROWS_AS(rig.wrinkleWeights(std::vector<float>(3, 0.0f)), std::invalid_argument);
}

TEST_CASE("a wrinkle layer naming no channel is refused with its name") {
    CHECK_THROWS_WITH_AS(face::Rig::parse(R"({"format": "facsimile.rig", "version": 1,
        "channels": [{"name": "Jaw", "kind": "jaw", "range": [0, 1], "pivot": [0, 0, 0], "axis": [1, 0, 0],
          "max_degrees": 20, "lip_corner_x": 2, "lip_ramp": 0.3, "cheek_ramp": 2, "fade_start_x": 4,
          "fade_end_x": 7, "mouth_line": [[0, 0], [1, 0]]}],
        "wrinkles": {"textures": ["w.png"], "depth": 0.05,
          "layers": [{"name": "lines", "texture": 0, "component": 0, "drivers": {"Frowner": 1}}]}})",
                                          "rig.json"),
                         doctest::Contains("wrinkles.layers[0].drivers.Frowner: is not a channel"),
                         face::RigError);
}

TEST_CASE("a jaw's corner weight outside 0..1 or a corner radius not above 0 is refused by name") {
    const auto jawWith = [](const std::string& fields) {
        return R"({"format": "facsimile.rig", "version": 1,
        "channels": [{"name": "Jaw", "kind": "jaw", "range": [0, 1], "pivot": [0, 0, 0], "axis": [1, 0, 0],
          "max_degrees": 20, "lip_corner_x": 2, "lip_ramp": 0.3, "cheek_ramp": 2, "fade_start_x": 4,
          "fade_end_x": 7, "mouth_line": [[0, 0], [1, 0]], )" +
               fields + "}]}";
    };
    CHECK_THROWS_WITH_AS(face::Rig::parse(jawWith(R"("corner_weight": 1.5)"), "rig.json"),
                         doctest::Contains("channels.Jaw.corner_weight: must be within 0..1"),
                         face::RigError);
    CHECK_THROWS_WITH_AS(face::Rig::parse(jawWith(R"("corner_radius": 0)"), "rig.json"),
                         doctest::Contains("channels.Jaw.corner_radius: must be greater than 0"),
                         face::RigError);
    const face::Rig rig =
        face::Rig::parse(jawWith(R"("corner_weight": 0.3, "corner_radius": 1.2)"), "rig.json");
    CHECK(rig.channel(0).jaw.corner_weight == doctest::Approx(0.3f));
    CHECK(rig.channel(0).jaw.corner_radius == doctest::Approx(1.2f));
}

TEST_CASE("a curved lid slit whose ends do not straddle the centre is refused by name") {
    const auto eyeWith = [](const std::string& slit) {
        return R"({"format": "facsimile.rig", "version": 1,
        "channels": [{"name": "Lid", "kind": "sphincter", "mode": "eye", "range": [0, 1],
          "centre": [0, 0, 0], "major_axis": [1, 0, 0], "normal": [0, 0, 1], "semi_major": 2,
          "semi_minor": 1, "depth": 1, "upper_reach": 0.5, "lower_reach": 0.2, )" +
               slit + "}]}";
    };
    CHECK_THROWS_WITH_AS(
        face::Rig::parse(eyeWith(R"("slit_start": [0.5, 0.1, 0], "slit_end": [1.5, 0.1, 0])"),
                         "rig.json"),
        doctest::Contains("channels.Lid.slit_end: the slit's ends must lie on either side"),
        face::RigError);
    CHECK_THROWS_WITH_AS(face::Rig::parse(eyeWith(R"("slit_start": [-1.5, 0.1, 0])"), "rig.json"),
                         doctest::Contains("channels.Lid.slit_end"), face::RigError);
    const face::Rig rig = face::Rig::parse(
        eyeWith(R"("slit_start": [-1.5, 0.1, 0], "slit_end": [1.5, 0.12, 0])"), "rig.json");
    CHECK(rig.channel(0).sphincter.curved_slit);
    CHECK(rig.channel(0).sphincter.slit_end.y == doctest::Approx(0.12f));
}
