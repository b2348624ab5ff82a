#pragma once
// The shipped face (data/face/rig.json), loaded once per test process and shared read-only by
// the panel tests of that process.

#include "face/face_model.hpp"

namespace facsimile::test {

const face::FaceModel& shippedFace();

}  // namespace facsimile::test
