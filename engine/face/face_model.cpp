#include "face/face_model.hpp"

#include "face/data_paths.hpp"

namespace facsimile::face {

FaceModel FaceModel::load(const std::filesystem::path& rig_path) {
    Rig rig = Rig::load(rig_path);
    Mesh mesh = Mesh::loadObj(rig_path.parent_path() / rig.meshFile());
    try {
        rig.place(mesh);
        RigInfluence influence = RigInfluence::build(rig, mesh);
        std::filesystem::path texture = rig_path.parent_path() / "skin.png";
        if (!std::filesystem::exists(texture)) texture.clear();
        std::vector<std::filesystem::path> wrinkles;
        for (const auto& name : rig.wrinkles().textures) {
            std::filesystem::path path = rig_path.parent_path() / name;
            if (!std::filesystem::exists(path)) {
                throw RigError("wrinkles.textures: " + path.string() + " does not exist");
            }
            wrinkles.push_back(std::move(path));
        }
        return FaceModel{std::move(mesh), std::move(rig), std::move(influence), std::move(texture),
                         std::move(wrinkles)};
    } catch (const RigError& e) {
        throw RigError(rig_path.string() + ": " + e.what());
    }
}

FaceModel FaceModel::loadDefault() {
    return load(dataDirectory() / "face" / "rig.json");
}

void FaceModel::deform(std::span<const float> activations, std::vector<glm::vec3>& positions,
                       std::vector<glm::vec3>& normals) const {
    positions.resize(mesh.vertexCount());
    normals.resize(mesh.vertexCount());
    DeformJob job{&mesh, &rig, &influence, activations, positions, normals};
    job.run();
}

}  // namespace facsimile::face
