// Midpoint subdivision for the deformation benchmarks: 4x the triangles a level, original
// vertices kept in place and in order, new vertices on the old edges, parts carried over, and a
// rig that still fits: the original vertices deform exactly as on the shipped mesh.

#include <doctest/doctest.h>

#include <algorithm>
#include <glm/geometric.hpp>
#include <set>
#include <utility>

#include "face/deform.hpp"
#include "face/subdivide.hpp"
#include "face_fixture.hpp"

using namespace facsimile;

namespace {

std::size_t edgeCount(const face::Mesh& mesh) {
    std::set<std::pair<std::uint32_t, std::uint32_t>> edges;
    for (const glm::uvec3& t : mesh.triangles)
        for (auto [a, b] : {std::pair{t.x, t.y}, std::pair{t.y, t.z}, std::pair{t.z, t.x}})
            edges.insert({std::min(a, b), std::max(a, b)});
    return edges.size();
}

}  // namespace

TEST_CASE("subdivision: 4x the triangles, a vertex per edge, originals first and unmoved") {
    const face::Mesh& mesh = test::shippedFace().mesh;
    const face::Mesh once = face::subdivide(mesh, 1);
    CHECK(once.triangles.size() == 4 * mesh.triangles.size());
    CHECK(once.vertexCount() == mesh.vertexCount() + edgeCount(mesh));
    CHECK(once.colours.size() == once.vertexCount());
    CHECK(once.uvs.size() == once.vertexCount());
    CHECK(once.vertex_part.size() == once.vertexCount());
    for (std::size_t v = 0; v < mesh.vertexCount(); ++v) {
        REQUIRE(once.positions[v] == mesh.positions[v]);
        REQUIRE(once.vertex_part[v] == mesh.vertex_part[v]);
    }
    // The middle child of triangle t joins the midpoints of its edges.
    const glm::uvec3 parent = mesh.triangles[7];
    const glm::uvec3 middle = once.triangles[4 * 7 + 3];
    CHECK(glm::distance(once.positions[middle.x],
                        (mesh.positions[parent.x] + mesh.positions[parent.y]) * 0.5f) < 1e-6f);
    CHECK(glm::distance(once.positions[middle.y],
                        (mesh.positions[parent.y] + mesh.positions[parent.z]) * 0.5f) < 1e-6f);
    REQUIRE(once.parts.size() == mesh.parts.size());
    for (std::size_t p = 0; p < mesh.parts.size(); ++p)
        CHECK(once.parts[p].triangles.size() == 4 * mesh.parts[p].triangles.size());
    const face::Mesh twice = face::subdivide(mesh, 2);
    CHECK(twice.triangles.size() == 16 * mesh.triangles.size());
    CHECK(face::subdivide(mesh, 0).vertexCount() == mesh.vertexCount());
    CHECK_THROWS_AS(face::subdivide(mesh, 5), face::MeshError);
    CHECK_THROWS_AS(face::subdivide(mesh, -1), face::MeshError);
}

TEST_CASE(
    "the rig fits a subdivided mesh: original vertices of the face deform exactly as before") {
    const face::FaceModel& model = test::shippedFace();
    const face::Mesh mesh = face::subdivide(model.mesh, 1);
    const face::RigInfluence influence = face::RigInfluence::build(model.rig, mesh);
    CHECK(influence.totalInfluences() > model.influence.totalInfluences());
    std::vector<float> activations;
    for (const face::Channel& channel : model.rig.channels())
        activations.push_back(channel.max_value * 0.5f);
    std::vector<glm::vec3> before, before_normals, after(mesh.vertexCount()),
        after_normals(mesh.vertexCount());
    model.deform(activations, before, before_normals);
    const face::DeformJob job{&mesh, &model.rig, &influence, activations, after, after_normals};
    job.run();
    // The head's followers blend the seam's nearest vertices, and the finer seam has more of
    // them, so there the two meshes agree closely rather than exactly.
    const auto& followers = model.rig.followers().parts;
    for (std::size_t v = 0; v < model.mesh.vertexCount(); ++v) {
        const std::string& part = model.mesh.parts[model.mesh.vertex_part[v]].name;
        const bool follows = std::find(followers.begin(), followers.end(), part) != followers.end();
        CAPTURE(part);
        REQUIRE(glm::distance(after[v], before[v]) < (follows ? 0.25f : 1e-5f));
    }
    std::vector<glm::vec3> reference(mesh.vertexCount()), reference_normals(mesh.vertexCount());
    const face::DeformJob slow{&mesh,       &model.rig, &influence,
                               activations, reference,  reference_normals};
    slow.runReference();
    for (std::size_t v = 0; v < mesh.vertexCount(); ++v)
        REQUIRE(glm::distance(after[v], reference[v]) < 1e-5f);
}
