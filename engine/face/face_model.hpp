#pragma once
// The face the engine owns: mesh, rig and their precomputed influence, loaded together.

#include <filesystem>
#include <memory>
#include <vector>

#include "face/deform.hpp"
#include "face/mesh.hpp"
#include "face/rig.hpp"

namespace facsimile::face {

struct FaceModel {
    Mesh mesh;
    Rig rig;
    RigInfluence influence;
    std::filesystem::path texture_path;  ///< skin texture beside the mesh; empty when there is none
    std::vector<std::filesystem::path> wrinkle_paths;  ///< rig.wrinkles().textures, resolved

    /// Loads `rig_path` and the mesh it names (relative to the rig's folder). Throws MeshError
    /// or RigError naming the file and field.
    static FaceModel load(const std::filesystem::path& rig_path);
    /// The shipped face: data/face/rig.json.
    static FaceModel loadDefault();

    /// Deforms into `positions`/`normals` (resized as needed). Throws DeformError.
    void deform(std::span<const float> activations, std::vector<glm::vec3>& positions,
                std::vector<glm::vec3>& normals) const;
};

}  // namespace facsimile::face
