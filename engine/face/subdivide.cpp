#include "face/subdivide.hpp"

#include <cstdint>
#include <limits>
#include <string>
#include <unordered_map>

namespace facsimile::face {
namespace {

constexpr int kMaxLevels = 4;

std::uint64_t edgeKey(std::uint32_t a, std::uint32_t b) {
    if (a > b) std::swap(a, b);
    return (static_cast<std::uint64_t>(a) << 32) | b;
}

Mesh subdivideOnce(const Mesh& mesh) {
    Mesh out;
    out.positions = mesh.positions;
    out.colours = mesh.colours;
    out.uvs = mesh.uvs;
    out.vertex_part = mesh.vertex_part;
    out.parts = mesh.parts;

    std::vector<std::uint8_t> triangle_part(mesh.triangles.size(), 0);
    for (std::size_t p = 0; p < mesh.parts.size(); ++p)
        for (std::uint32_t t : mesh.parts[p].triangles)
            triangle_part[t] = static_cast<std::uint8_t>(p);

    if (mesh.positions.size() + 3 * mesh.triangles.size() >
        std::numeric_limits<std::uint32_t>::max())
        throw MeshError("subdivide: the mesh would have more than 2^32 vertices");
    std::unordered_map<std::uint64_t, std::uint32_t> midpoints;
    midpoints.reserve(mesh.triangles.size() * 2);
    auto midpoint = [&](std::uint32_t a, std::uint32_t b, std::uint8_t part) {
        const auto [it, inserted] =
            midpoints.try_emplace(edgeKey(a, b), static_cast<std::uint32_t>(out.positions.size()));
        if (!inserted) return it->second;
        out.positions.push_back((mesh.positions[a] + mesh.positions[b]) * 0.5f);
        out.colours.push_back((mesh.colours[a] + mesh.colours[b]) * 0.5f);
        const glm::vec2 ua = mesh.uvs[a], ub = mesh.uvs[b];
        out.uvs.push_back(ua.x < 0.0f || ub.x < 0.0f ? glm::vec2(-1.0f, -1.0f) : (ua + ub) * 0.5f);
        out.vertex_part.push_back(part);
        return it->second;
    };

    out.triangles.reserve(mesh.triangles.size() * 4);
    for (std::size_t t = 0; t < mesh.triangles.size(); ++t) {
        const glm::uvec3 tri = mesh.triangles[t];
        const std::uint8_t part = triangle_part[t];
        const std::uint32_t ab = midpoint(tri.x, tri.y, part);
        const std::uint32_t bc = midpoint(tri.y, tri.z, part);
        const std::uint32_t ca = midpoint(tri.z, tri.x, part);
        out.triangles.push_back({tri.x, ab, ca});
        out.triangles.push_back({ab, tri.y, bc});
        out.triangles.push_back({ca, bc, tri.z});
        out.triangles.push_back({ab, bc, ca});
    }
    for (MeshPart& part : out.parts) {
        std::vector<std::uint32_t> children;
        children.reserve(part.triangles.size() * 4);
        for (std::uint32_t t : part.triangles)
            for (std::uint32_t k = 0; k < 4; ++k) children.push_back(4 * t + k);
        part.triangles = std::move(children);
    }
    return out;
}

}  // namespace

Mesh subdivide(const Mesh& mesh, int levels) {
    if (levels < 0 || levels > kMaxLevels)
        throw MeshError("subdivide: " + std::to_string(levels) + " levels is outside 0.." +
                        std::to_string(kMaxLevels));
    Mesh result = mesh;
    for (int level = 0; level < levels; ++level) result = subdivideOnce(result);
    return result;
}

}  // namespace facsimile::face
