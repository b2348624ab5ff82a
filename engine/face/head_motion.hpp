#pragma once
// The rigid movements of FACS AU 51-58 (head) and 61-64 (eyes): the pose a set of activations
// asks for, the per-vertex weights precomputed from the rest mesh, and their application after
// the muscles, the jaw and the seam followers (deform.hpp, steps 4 and 5).
//
// Stateless functions over immutable data; safe to call from any thread on buffers the caller
// owns.

#include <cstdint>
#include <glm/vec3.hpp>
#include <span>
#include <vector>

#include "face/mesh.hpp"
#include "face/rig.hpp"

namespace facsimile::face {

/// What the head and eye channels ask for, summed over channels of each axis (rig.hpp's
/// conventions: yaw > 0 to the subject's left, pitch > 0 up, roll > 0 crown to the left shoulder).
struct HeadPose {
    float yaw_degrees{0}, pitch_degrees{0}, roll_degrees{0};
    float forward_cm{0};
    float eye_yaw_degrees{0}, eye_pitch_degrees{0};

    bool headMoves() const {
        return yaw_degrees != 0 || pitch_degrees != 0 || roll_degrees != 0 || forward_cm != 0;
    }
    bool eyesMove() const { return eye_yaw_degrees != 0 || eye_pitch_degrees != 0; }
};

/// The pose of `activations` (one per rig channel, rig order). Throws std::invalid_argument when
/// the count does not match the rig.
HeadPose headPoseOf(const Rig& rig, std::span<const float> activations);

/// One eye's precomputed data.
struct EyeWeights {
    glm::vec3 centre{};                  ///< of the eyeball part's rest bounding box
    glm::vec3 slit{};                    ///< midway between the eye's corners at rest
    std::vector<std::uint32_t> eyeball;  ///< the part's vertices
    /// Lid skin round the eye: vertex, its weight on the upper and on the lower lid's follow.
    struct Lid {
        std::uint32_t vertex{};
        float upper{0}, lower{0};
    };
    std::vector<Lid> lids;
    std::vector<int> upper_margin, lower_margin;  ///< landmark vertices: how open the eye is
    float rest_aperture{0};  ///< cm the upper margin lies above the lower at rest
    float rest_gap{0};       ///< cm between the margins at rest (a distance, not a height)
};

/// Per-vertex weights of the head-on-neck chain and the eyes, from the rest mesh. Immutable.
struct HeadMotionWeights {
    std::vector<float> head;  ///< 0..1 per vertex: share of the head joint's rotation
    std::vector<float> neck;  ///< 0..1 per vertex: share of the neck joint's rotation
    std::vector<EyeWeights> eyes;
};

/// Throws RigError when an eye part or landmark is missing from the mesh. Empty weights (no
/// vertex moves) when the rig has no head_motion or eye_motion.
HeadMotionWeights computeHeadMotionWeights(const Rig& rig, const Mesh& mesh);

/// How far the lids of `eye` have closed in `positions` (a deformed pose, the head turned or not):
/// 0 as open as at rest (or wider), 1 when the margins touch. It measures the distance between the
/// margins, so a turned head does not change it; a shut eye stays a little short of 1, since the
/// upper margin closes in front of the lower.
float lidClosure(const EyeWeights& eye, std::span<const glm::vec3> positions);

/// Turns the eyes and moves the lids with their pitch (on `positions`, already deformed by the
/// muscles), then turns the head on the neck; leaves positions unchanged for a rest pose.
void applyHeadPose(const Rig& rig, const HeadMotionWeights& weights, const HeadPose& pose,
                   std::span<glm::vec3> positions);

}  // namespace facsimile::face
