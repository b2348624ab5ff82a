// The OBJ mesh loader. A mesh that loads has only triangles over existing vertices, every vertex
// in a part, and normals that can be computed.

#include <cmath>
#include <string>
#include <vector>

#include "face/mesh.hpp"
#include "fuzz_support.hpp"

using namespace facsimile;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    face::Mesh mesh;
    try {
        mesh = face::Mesh::parseObj(fuzz::asText(data, size), "fuzz.obj");
    } catch (const face::MeshError& error) {
        FUZZ_CHECK(std::string_view(error.what()).substr(0, 9) == "fuzz.obj:");
        return 0;
    }
    const std::size_t vertices = mesh.vertexCount();
    FUZZ_CHECK(vertices > 0 && !mesh.triangles.empty());
    FUZZ_CHECK(mesh.colours.size() == vertices && mesh.uvs.size() == vertices &&
               mesh.vertex_part.size() == vertices);
    for (const glm::uvec3& triangle : mesh.triangles)
        for (int corner = 0; corner < 3; ++corner) FUZZ_CHECK(triangle[corner] < vertices);
    for (std::uint8_t part : mesh.vertex_part) FUZZ_CHECK(part < mesh.parts.size());
    for (const face::MeshPart& part : mesh.parts)
        for (std::uint32_t triangle : part.triangles) FUZZ_CHECK(triangle < mesh.triangles.size());
    std::vector<glm::vec3> normals(vertices);
    face::computeNormals(mesh.positions, mesh.triangles, normals);
    return 0;
}
