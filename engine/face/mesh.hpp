#pragma once
// The face mesh: rest positions, per-vertex colours and UVs, triangles, and named parts
// (skin, eyeballs, mouth cavity, teeth). Loaded from an OBJ file with `g` groups and the
// common `v x y z r g b` colour extension. A Mesh is immutable after loading.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace facsimile::face {

/// Thrown for a mesh file that cannot be used; the message names the file, line and reason.
class MeshError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct MeshPart {
    std::string name;
    std::vector<std::uint32_t> triangles;  ///< indices into Mesh::triangles
};

class Mesh {
public:
    static Mesh loadObj(const std::filesystem::path& path);
    static Mesh parseObj(std::string_view text, const std::string& origin);

    std::vector<glm::vec3> positions;    ///< rest positions, cm
    std::vector<glm::vec3> colours;      ///< linear RGB 0..1
    std::vector<glm::vec2> uvs;          ///< skin texture coordinates; x < 0 where untextured
    std::vector<std::uint8_t> vertex_part;  ///< part index of each vertex (first group using it)
    std::vector<glm::uvec3> triangles;   ///< counter-clockwise seen from outside
    std::vector<MeshPart> parts;

    std::size_t vertexCount() const { return positions.size(); }
    std::optional<std::size_t> partIndex(std::string_view name) const;
};

/// Area-weighted vertex normals of `positions` over `triangles`, written into `normals`, which
/// must have as many elements as `positions`. Deterministic: triangles are accumulated in order.
void computeNormals(std::span<const glm::vec3> positions, std::span<const glm::uvec3> triangles,
                    std::span<glm::vec3> normals);

}  // namespace facsimile::face

namespace facsimile::face {

/// Writes a deformed face as Wavefront OBJ (positions, skin UVs, normals, one group per part),
/// atomically. Throws MeshError naming the file and the reason.
void writeObj(const std::filesystem::path& path, const Mesh& mesh, std::span<const glm::vec3> positions,
              std::span<const glm::vec3> normals);

}  // namespace facsimile::face
