#pragma once
// The shipped face, loaded once per test binary, and helpers to deform it by channel name.

#include <string>
#include <utility>
#include <vector>

#include <glm/vec3.hpp>

#include "face/face_model.hpp"

namespace facsimile::test {

inline const face::FaceModel& shippedFace() {
    static const face::FaceModel model =
        face::FaceModel::load(std::string(FACSIMILE_TEST_DATA_DIR) + "/face/rig.json");
    return model;
}

struct Pose {
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals;
    glm::vec3 at(const std::string& landmark) const {
        return positions[static_cast<std::size_t>(shippedFace().rig.landmark(landmark))];
    }
};

inline Pose deformed(const std::vector<std::pair<std::string, float>>& muscles) {
    const auto& model = shippedFace();
    Pose pose;
    model.deform(face::activationsByName(model.rig, muscles), pose.positions, pose.normals);
    return pose;
}

inline glm::vec3 rest(const std::string& landmark) {
    const auto& model = shippedFace();
    return model.mesh.positions[static_cast<std::size_t>(model.rig.landmark(landmark))];
}

}  // namespace facsimile::test
