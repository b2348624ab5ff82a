#include "shipped_face.hpp"

#include <string>

namespace facsimile::test {

const face::FaceModel& shippedFace() {
    static const face::FaceModel model =
        face::FaceModel::load(std::string(FACSIMILE_TEST_DATA_DIR) + "/face/rig.json");
    return model;
}

}  // namespace facsimile::test
