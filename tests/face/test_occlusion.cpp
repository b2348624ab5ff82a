// Ambient occlusion of a still mesh: open ground is fully lit, the floor of a hollow less, a
// point sealed in a box not at all, walls beyond the reach hide nothing; and on the shipped head
// the hollows a photograph shows dark are darker than the open cheek and forehead.

#include <doctest/doctest.h>

#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "face/occlusion.hpp"
#include "face_fixture.hpp"

using namespace facsimile;

namespace {

// A triangulated mesh built up face by face, each quad as two triangles.
struct Shape {
    std::vector<glm::vec3> positions;
    std::vector<glm::uvec3> triangles;

    std::uint32_t point(glm::vec3 p) {
        positions.push_back(p);
        return static_cast<std::uint32_t>(positions.size() - 1);
    }
    void quad(glm::vec3 a, glm::vec3 b, glm::vec3 c, glm::vec3 d) {
        const std::uint32_t i = point(a), j = point(b), k = point(c), l = point(d);
        triangles.emplace_back(i, j, k);
        triangles.emplace_back(i, k, l);
    }
};

// The open value of a probe point at `at` looking along `normal` among the shape's triangles.
float openAt(Shape shape, glm::vec3 at, glm::vec3 normal, face::OcclusionSettings settings = {}) {
    const std::uint32_t probe = shape.point(at);
    std::vector<glm::vec3> normals(shape.positions.size(), glm::vec3(0, 0, 1));
    normals[probe] = normal;
    const std::uint32_t receivers[] = {probe};
    return face::ambientOcclusion(shape.positions, normals, shape.triangles, receivers,
                                  settings)[probe];
}

// A square floor of half-width `half` at z = 0 and, when `wall_height` > 0, four walls round it.
Shape cup(float half, float wall_height) {
    Shape shape;
    const float h = half;
    shape.quad({-h, -h, 0}, {h, -h, 0}, {h, h, 0}, {-h, h, 0});
    if (wall_height > 0.0f) {
        const float w = wall_height;
        shape.quad({-h, -h, 0}, {-h, -h, w}, {h, -h, w}, {h, -h, 0});
        shape.quad({h, -h, 0}, {h, -h, w}, {h, h, w}, {h, h, 0});
        shape.quad({h, h, 0}, {h, h, w}, {-h, h, w}, {-h, h, 0});
        shape.quad({-h, h, 0}, {-h, h, w}, {-h, -h, w}, {-h, -h, 0});
    }
    return shape;
}

}  // namespace

TEST_CASE(
    "ambient occlusion: open ground is fully open, a hollow's floor less, a sealed box not at "
    "all") {
    const glm::vec3 up(0, 0, 1);
    CHECK(openAt(cup(1.0f, 0.0f), {0, 0, 0.001f}, up) == doctest::Approx(1.0f));
    const float shallow = openAt(cup(1.0f, 0.5f), {0, 0, 0.001f}, up);
    const float deep = openAt(cup(1.0f, 2.0f), {0, 0, 0.001f}, up);
    CHECK(shallow < 0.95f);
    CHECK(deep < shallow);
    Shape sealed = cup(1.0f, 2.0f);
    sealed.quad({-1, -1, 2}, {-1, 1, 2}, {1, 1, 2}, {1, -1, 2});
    CHECK(openAt(sealed, {0, 0, 0.001f}, up) < deep);
    CHECK(openAt(sealed, {0, 0, 0.001f}, up, {64, 100.0f}) < 0.05f);
    // Walls further away than the reach hide nothing.
    CHECK(openAt(cup(10.0f, 2.0f), {0, 0, 0.001f}, up, {64, 3.0f}) == doctest::Approx(1.0f));
    // Above the cup, looking up: nothing hides the sky.
    CHECK(openAt(cup(1.0f, 2.0f), {0, 0, 3.0f}, up) == doctest::Approx(1.0f));
}

TEST_CASE(
    "ambient occlusion: only the receivers are worked out, and bad input is refused by name") {
    Shape shape = cup(1.0f, 1.0f);
    const std::uint32_t inside = shape.point({0, 0, 0.01f});
    const std::vector<glm::vec3> normals(shape.positions.size(), glm::vec3(0, 0, 1));
    const std::uint32_t receivers[] = {inside};
    const std::vector<float> open =
        face::ambientOcclusion(shape.positions, normals, shape.triangles, receivers);
    REQUIRE(open.size() == shape.positions.size());
    CHECK(open[inside] < 0.9f);
    for (std::size_t v = 0; v < open.size(); ++v)
        if (v != inside) CHECK(open[v] == 1.0f);
    // The same input gives the same values.
    CHECK(face::ambientOcclusion(shape.positions, normals, shape.triangles, receivers) == open);

    const std::vector<glm::vec3> too_few(2, glm::vec3(0, 0, 1));
    CHECK_THROWS_WITH_AS(
        face::ambientOcclusion(shape.positions, too_few, shape.triangles, receivers),
        doctest::Contains("one normal a vertex"), std::invalid_argument);
    const std::uint32_t missing[] = {static_cast<std::uint32_t>(shape.positions.size())};
    CHECK_THROWS_WITH_AS(face::ambientOcclusion(shape.positions, normals, shape.triangles, missing),
                         doctest::Contains("receiver names a vertex"), std::invalid_argument);
    std::vector<glm::uvec3> broken = shape.triangles;
    broken.emplace_back(0, 1, 999);
    CHECK_THROWS_WITH_AS(face::ambientOcclusion(shape.positions, normals, broken, receivers),
                         doctest::Contains("triangle names a vertex"), std::invalid_argument);
}

TEST_CASE("ambient occlusion of the shipped head: the hollows are darker than the open face") {
    const face::FaceModel& model = test::shippedFace();
    const face::Mesh& mesh = model.mesh;
    std::vector<glm::vec3> normals(mesh.vertexCount());
    face::computeNormals(mesh.positions, mesh.triangles, normals);
    std::vector<std::uint32_t> receivers(mesh.vertexCount());
    std::iota(receivers.begin(), receivers.end(), 0u);
    const std::vector<float> open =
        face::ambientOcclusion(mesh.positions, normals, mesh.triangles, receivers);
    const auto at = [&](const char* landmark) {
        return open[static_cast<std::size_t>(model.rig.landmark(landmark))];
    };
    INFO("inner eye corners ", at("eye_inner_corner_left"), " ", at("eye_inner_corner_right"));
    INFO("cheeks ", at("cheek_left"), " ", at("cheek_right"), ", forehead ", at("forehead_top"));
    for (const char* open_place : {"cheek_left", "cheek_right", "forehead_top", "nose_tip"})
        CHECK(at(open_place) > 0.95f);
    for (const char* hollow : {"eye_inner_corner_left", "eye_inner_corner_right"})
        CHECK(at(hollow) < 0.85f);
    // The meeting line of the lips lies in the lips' own shade.
    CHECK(at("upper_inner_lip") < at("upper_lip"));
}
