// The deformation job: validation, determinism, and the precompute matching the full loop.

#include <cmath>
#include <limits>

#include <doctest/doctest.h>
#include <glm/geometric.hpp>

#include "face/face_fixture.hpp"

using namespace facsimile;
using facsimile::test::shippedFace;

namespace {

std::vector<float> allChannelsActive(const face::Rig& rig, float fraction) {
    std::vector<float> values;
    for (const auto& c : rig.channels()) values.push_back(c.max_value * fraction);
    return values;
}

}  // namespace

TEST_CASE("the shipped rig has the paper's 24 channels by name") {
    const auto& rig = shippedFace().rig;
    for (const char* base : {"Zygomatic_Major", "Angular_Depressor", "Frontalis_Inner", "Frontalis_Major",
                             "Frontalis_Outer", "Labi_Nasi", "Inner_Labi_Nasi", "Lateral_Corigator",
                             "Secondary_Frontalis"}) {
        for (const char* side : {"Left_", "Right_"}) {
            auto index = rig.channelIndex(std::string(side) + base);
            REQUIRE(index);
            CHECK(rig.channel(*index).kind == face::ChannelKind::Linear);
        }
    }
    int sphincters = 0, sheets = 0, jaws = 0;
    for (const auto& c : rig.channels()) {
        if (c.kind == face::ChannelKind::Sheet) ++sheets;
        if (c.kind == face::ChannelKind::Jaw) ++jaws;
    }
    for (const char* s : {"Orbicularis_Oris", "Left_Orbicularis_Oculi", "Right_Orbicularis_Oculi"}) {
        REQUIRE(rig.channelIndex(s));
        CHECK(rig.channel(*rig.channelIndex(s)).kind == face::ChannelKind::Sphincter);
        ++sphincters;
    }
    CHECK(sphincters == 3);
    CHECK(sheets == 2);
    CHECK(jaws == 1);
}

TEST_CASE("the shipped mesh: canonical skin plus eyes, cavity and teeth") {
    const auto& mesh = shippedFace().mesh;
    auto skin = mesh.partIndex("skin");
    REQUIRE(skin);
    // The canonical triangles less the mouth's and eyes' closing ones, plus one more for each of
    // the 32 lid-margin edges, split at a vertex added on the margin's curve.
    CHECK(mesh.parts[*skin].triangles.size() == 898 - 18 - 14 - 14 + 32);
    for (const char* part : {"eye_left", "eye_right", "mouth_cavity", "teeth_upper", "teeth_lower"}) {
        CAPTURE(part);
        REQUIRE(mesh.partIndex(part));
        CHECK(!mesh.parts[*mesh.partIndex(part)].triangles.empty());
    }
    for (std::size_t v = 0; v < 468 + 32; ++v) CHECK(mesh.vertex_part[v] == *skin);
}

TEST_CASE("precomputed influences give the same result as the every-vertex loop") {
    const auto& model = shippedFace();
    auto activations = allChannelsActive(model.rig, 0.6f);
    std::vector<glm::vec3> fast(model.mesh.vertexCount()), slow(model.mesh.vertexCount());
    std::vector<glm::vec3> fast_n(model.mesh.vertexCount()), slow_n(model.mesh.vertexCount());
    face::DeformJob job{&model.mesh, &model.rig, &model.influence, activations, fast, fast_n};
    job.run();
    face::DeformJob reference{&model.mesh, &model.rig, &model.influence, activations, slow, slow_n};
    reference.runReference();
    for (std::size_t v = 0; v < fast.size(); ++v) {
        CHECK(glm::distance(fast[v], slow[v]) < 1e-5f);
        CHECK(glm::distance(fast_n[v], slow_n[v]) < 1e-4f);
    }
    // Each muscle visits only its zone: far fewer than every vertex of every channel.
    CHECK(model.influence.totalInfluences() < model.mesh.vertexCount() * model.rig.channelCount() / 4);
}

TEST_CASE("deformation is deterministic and normals are unit length") {
    const auto& model = shippedFace();
    auto activations = allChannelsActive(model.rig, 1.0f);
    std::vector<glm::vec3> a, an, b, bn;
    model.deform(activations, a, an);
    model.deform(activations, b, bn);
    CHECK(a == b);
    CHECK(an == bn);
    for (const auto& n : an) CHECK(std::abs(glm::length(n) - 1.0f) < 1e-4f);
    for (const auto& p : a) CHECK((std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)));
}

TEST_CASE("deformation validates its input") {
    const auto& model = shippedFace();
    std::vector<float> activations(model.rig.channelCount(), 0.0f);
    std::vector<glm::vec3> positions(model.mesh.vertexCount()), normals(model.mesh.vertexCount());
    face::DeformJob job{&model.mesh, &model.rig, &model.influence, activations, positions, normals};
    CHECK_NOTHROW(job.validate());

    SUBCASE("non-finite value") {
        activations[0] = std::numeric_limits<float>::quiet_NaN();
        CHECK_THROWS_WITH_AS(job.validate(), doctest::Contains("Left_Zygomatic_Major is not a finite number"),
                             face::DeformError);
    }
    SUBCASE("out of range") {
        activations[*model.rig.channelIndex("Jaw")] = 1.5f;
        CHECK_THROWS_WITH_AS(job.validate(), doctest::Contains("Jaw = 1.5"), face::DeformError);
    }
    SUBCASE("wrong number of activations") {
        std::vector<float> short_list(3, 0.0f);
        job.activations = short_list;
        CHECK_THROWS_WITH_AS(job.validate(), doctest::Contains("3 activations"), face::DeformError);
    }
    SUBCASE("output buffer of the wrong size") {
        std::vector<glm::vec3> small(10);
        job.positions = small;
        CHECK_THROWS_WITH_AS(job.validate(), doctest::Contains("positions buffer holds 10"), face::DeformError);
    }
    SUBCASE("missing rig") {
        job.rig = nullptr;
        CHECK_THROWS_AS(job.validate(), face::DeformError);
    }
    SUBCASE("unknown channel name") {
        CHECK_THROWS_WITH_AS(face::activationsByName(model.rig, {{"Left_Nose_Flute", 1.0f}}),
                             doctest::Contains("Left_Nose_Flute"), face::DeformError);
    }
}
