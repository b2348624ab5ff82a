#include "face/mesh.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <cmath>
#include <fstream>
#include <sstream>

#include <glm/geometric.hpp>

namespace facsimile::face {
namespace {

std::vector<std::string_view> splitWords(std::string_view line) {
    std::vector<std::string_view> words;
    std::size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
        std::size_t start = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
        if (i > start) words.push_back(line.substr(start, i - start));
    }
    return words;
}

[[noreturn]] void fail(const std::string& origin, std::size_t line, const std::string& why) {
    throw MeshError(origin + ":" + std::to_string(line) + ": " + why);
}

// "'WORD' WHAT", built by appending: GCC 12 at -O3 falsely reports -Wrestrict on
// "'" + std::string(word), a character string put in front of a temporary std::string.
std::string quotedWord(std::string_view word, std::string_view what) {
    std::string text;
    text.reserve(word.size() + what.size() + 3);
    text += '\'';
    text += word;
    text += "' ";
    text += what;
    return text;
}

float parseFloat(std::string_view word, const std::string& origin, std::size_t line) {
    float value = 0;
    auto [end, error] = std::from_chars(word.data(), word.data() + word.size(), value);
    if (error != std::errc() || end != word.data() + word.size() || !std::isfinite(value)) {
        fail(origin, line, quotedWord(word, "is not a finite number"));
    }
    return value;
}

long parseIndex(std::string_view word, const std::string& origin, std::size_t line) {
    long value = 0;
    auto [end, error] = std::from_chars(word.data(), word.data() + word.size(), value);
    if (error != std::errc() || end != word.data() + word.size()) {
        fail(origin, line, quotedWord(word, "is not a vertex index"));
    }
    return value;
}

}  // namespace

std::optional<std::size_t> Mesh::partIndex(std::string_view name) const {
    for (std::size_t i = 0; i < parts.size(); ++i) {
        if (parts[i].name == name) return i;
    }
    return std::nullopt;
}

Mesh Mesh::loadObj(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw MeshError(path.string() + ": cannot open the mesh file");
    std::ostringstream text;
    text << in.rdbuf();
    return parseObj(text.str(), path.string());
}

Mesh Mesh::parseObj(std::string_view text, const std::string& origin) {
    Mesh mesh;
    std::vector<glm::vec2> texcoords;
    std::vector<int> uv_of_vertex;
    constexpr std::uint8_t kUnassigned = 0xFF;
    std::size_t current_part = 0;
    bool have_part = false;
    std::size_t line_number = 0;
    std::size_t pos = 0;
    while (pos <= text.size()) {
        std::size_t end = text.find('\n', pos);
        if (end == std::string_view::npos) end = text.size();
        std::string_view line = text.substr(pos, end - pos);
        pos = end + 1;
        ++line_number;
        auto words = splitWords(line);
        if (words.empty() || words[0][0] == '#') continue;
        const auto& tag = words[0];
        if (tag == "v") {
            if (words.size() != 4 && words.size() != 7) {
                fail(origin, line_number, "a vertex needs 3 coordinates (and optionally 3 colours)");
            }
            mesh.positions.push_back({parseFloat(words[1], origin, line_number),
                                      parseFloat(words[2], origin, line_number),
                                      parseFloat(words[3], origin, line_number)});
            glm::vec3 colour(0.8f);
            if (words.size() == 7) {
                colour = {parseFloat(words[4], origin, line_number),
                          parseFloat(words[5], origin, line_number),
                          parseFloat(words[6], origin, line_number)};
            }
            mesh.colours.push_back(colour);
        } else if (tag == "vt") {
            if (words.size() < 3) fail(origin, line_number, "a texture coordinate needs u and v");
            texcoords.push_back(
                {parseFloat(words[1], origin, line_number), parseFloat(words[2], origin, line_number)});
        } else if (tag == "g" || tag == "o") {
            std::string name = words.size() > 1 ? std::string(words[1]) : "default";
            auto existing = mesh.partIndex(name);
            if (!existing) {
                if (mesh.parts.size() >= kUnassigned) fail(origin, line_number, "too many groups");
                mesh.parts.push_back({name, {}});
                existing = mesh.parts.size() - 1;
            }
            current_part = *existing;
            have_part = true;
        } else if (tag == "f") {
            if (words.size() != 4) fail(origin, line_number, "only triangles are supported");
            if (!have_part) {
                mesh.parts.push_back({"default", {}});
                current_part = mesh.parts.size() - 1;
                have_part = true;
            }
            if (mesh.vertex_part.size() < mesh.positions.size()) {
                mesh.vertex_part.resize(mesh.positions.size(), kUnassigned);
                uv_of_vertex.resize(mesh.positions.size(), -1);
            }
            glm::uvec3 triangle{};
            for (int corner = 0; corner < 3; ++corner) {
                std::string_view word = words[1 + corner];
                std::size_t slash = word.find('/');
                long index = parseIndex(word.substr(0, slash), origin, line_number);
                if (index < 0) index = static_cast<long>(mesh.positions.size()) + index + 1;
                if (index < 1 || index > static_cast<long>(mesh.positions.size())) {
                    fail(origin, line_number,
                         "vertex " + std::to_string(index) + " does not exist (there are " +
                             std::to_string(mesh.positions.size()) + ")");
                }
                auto vertex = static_cast<std::uint32_t>(index - 1);
                triangle[corner] = vertex;
                if (mesh.vertex_part[vertex] == kUnassigned) {
                    mesh.vertex_part[vertex] = static_cast<std::uint8_t>(current_part);
                }
                if (slash != std::string_view::npos) {
                    std::string_view rest = word.substr(slash + 1);
                    std::string_view uv_word = rest.substr(0, rest.find('/'));
                    if (!uv_word.empty()) {
                        long uv = parseIndex(uv_word, origin, line_number);
                        if (uv < 1 || uv > static_cast<long>(texcoords.size())) {
                            fail(origin, line_number,
                                 "texture coordinate " + std::to_string(uv) + " does not exist");
                        }
                        uv_of_vertex[vertex] = static_cast<int>(uv - 1);
                    }
                }
            }
            mesh.parts[current_part].triangles.push_back(
                static_cast<std::uint32_t>(mesh.triangles.size()));
            mesh.triangles.push_back(triangle);
        }
        // Other OBJ statements (vn, usemtl, s, ...) carry nothing the face needs.
    }
    if (mesh.positions.empty()) throw MeshError(origin + ": the mesh has no vertices");
    if (mesh.triangles.empty()) throw MeshError(origin + ": the mesh has no triangles");
    mesh.vertex_part.resize(mesh.positions.size(), kUnassigned);
    uv_of_vertex.resize(mesh.positions.size(), -1);
    mesh.uvs.resize(mesh.positions.size(), glm::vec2(-1.0f));
    for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
        if (mesh.vertex_part[v] == kUnassigned) {
            throw MeshError(origin + ": vertex " + std::to_string(v + 1) + " is used by no triangle");
        }
        if (uv_of_vertex[v] >= 0) mesh.uvs[v] = texcoords[static_cast<std::size_t>(uv_of_vertex[v])];
    }
    return mesh;
}

void computeNormals(std::span<const glm::vec3> positions, std::span<const glm::uvec3> triangles,
                    std::span<glm::vec3> normals) {
    std::fill(normals.begin(), normals.end(), glm::vec3(0.0f));
    for (const auto& t : triangles) {
        // The cross product's length is twice the area, so larger triangles weigh more.
        glm::vec3 n = glm::cross(positions[t.y] - positions[t.x], positions[t.z] - positions[t.x]);
        normals[t.x] += n;
        normals[t.y] += n;
        normals[t.z] += n;
    }
    for (auto& n : normals) {
        float len = glm::length(n);
        n = len > 1e-12f ? n / len : glm::vec3(0, 0, 1);
    }
}

}  // namespace facsimile::face

namespace facsimile::face {

void writeObj(const std::filesystem::path& path, const Mesh& mesh, std::span<const glm::vec3> positions,
              std::span<const glm::vec3> normals) {
    if (positions.size() != mesh.vertexCount() || normals.size() != mesh.vertexCount()) {
        throw MeshError(path.string() + ": the pose does not match the mesh");
    }
    std::ostringstream out;
    out << "# facsimile face export: " << mesh.vertexCount() << " vertices, " << mesh.triangles.size()
        << " triangles, cm, +y up, the face looks toward +z\n";
    char line[160];
    for (const auto& p : positions) {
        std::snprintf(line, sizeof line, "v %.5f %.5f %.5f\n", static_cast<double>(p.x), static_cast<double>(p.y),
                      static_cast<double>(p.z));
        out << line;
    }
    for (const auto& uv : mesh.uvs) {
        std::snprintf(line, sizeof line, "vt %.6f %.6f\n", static_cast<double>(std::max(uv.x, 0.0f)),
                      static_cast<double>(1.0f - std::max(uv.y, 0.0f)));
        out << line;
    }
    for (const auto& n : normals) {
        std::snprintf(line, sizeof line, "vn %.4f %.4f %.4f\n", static_cast<double>(n.x), static_cast<double>(n.y),
                      static_cast<double>(n.z));
        out << line;
    }
    for (const auto& part : mesh.parts) {
        out << "g " << part.name << "\n";
        for (auto t : part.triangles) {
            const auto& tri = mesh.triangles[t];
            out << "f";
            for (int k = 0; k < 3; ++k) {
                auto i = tri[k] + 1;
                out << ' ' << i << '/' << i << '/' << i;
            }
            out << "\n";
        }
    }
    std::filesystem::path temporary = path;
    temporary += ".tmp";
    {
        std::ofstream file(temporary, std::ios::binary | std::ios::trunc);
        if (!file) throw MeshError(path.string() + ": cannot write: " + std::strerror(errno));
        file << out.str();
        file.close();
        if (!file) {
            std::filesystem::remove(temporary);
            throw MeshError(path.string() + ": writing failed (disk full?)");
        }
    }
    std::error_code error;
    std::filesystem::rename(temporary, path, error);
    if (error) {
        std::filesystem::remove(temporary);
        throw MeshError(path.string() + ": cannot replace the file: " + error.message());
    }
}

}  // namespace facsimile::face
