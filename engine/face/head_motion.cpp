#include "face/head_motion.hpp"

#include <algorithm>
#include <cmath>
#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>
#include <limits>
#include <stdexcept>
#include <string>

namespace facsimile::face {
namespace {

constexpr float kRadiansPerDegree = 3.14159265358979f / 180.0f;

float smoothRamp(float edge0, float edge1, float x) {
    const float t = std::clamp((x - edge0) / (edge1 - edge0), 0.0f, 1.0f);
    return t * t * (3.0f - 2.0f * t);
}

// Elementary rotations (radians), right-handed, as columns.
glm::mat3 aboutY(float a) {
    const float c = std::cos(a), s = std::sin(a);
    return glm::mat3(glm::vec3(c, 0, -s), glm::vec3(0, 1, 0), glm::vec3(s, 0, c));
}
glm::mat3 aboutX(float a) {
    const float c = std::cos(a), s = std::sin(a);
    return glm::mat3(glm::vec3(1, 0, 0), glm::vec3(0, c, s), glm::vec3(0, -s, c));
}
glm::mat3 aboutZ(float a) {
    const float c = std::cos(a), s = std::sin(a);
    return glm::mat3(glm::vec3(c, s, 0), glm::vec3(-s, c, 0), glm::vec3(0, 0, 1));
}

// The rig's conventions in the mesh frame (+x the subject's left, +y up, +z out of the face):
// a yaw to the left is +y, looking up is -x (the nose rises), a tilt to the left is -z.
glm::mat3 headRotation(float yaw_degrees, float pitch_degrees, float roll_degrees, float share) {
    return aboutY(share * yaw_degrees * kRadiansPerDegree) *
           aboutX(-share * pitch_degrees * kRadiansPerDegree) *
           aboutZ(-share * roll_degrees * kRadiansPerDegree);
}

glm::vec3 meanOf(const std::vector<int>& vertices, std::span<const glm::vec3> positions) {
    glm::vec3 sum{0.0f};
    for (int v : vertices) sum += positions[static_cast<std::size_t>(v)];
    return vertices.empty() ? sum : sum / static_cast<float>(vertices.size());
}

const std::vector<int>& landmarkSet(const Rig& rig, const std::string& name,
                                    const std::string& where) {
    auto it = rig.landmarkVertices().find(name);
    if (it == rig.landmarkVertices().end())
        throw RigError(where + ": no landmark named '" + name + "'");
    for (int v : it->second) {
        if (v < 0) throw RigError(where + ": landmark '" + name + "' has a negative vertex");
    }
    return it->second;
}

}  // namespace

HeadPose headPoseOf(const Rig& rig, std::span<const float> activations) {
    if (activations.size() != rig.channelCount()) {
        throw std::invalid_argument("head pose: " + std::to_string(activations.size()) +
                                    " activations for " + std::to_string(rig.channelCount()) +
                                    " channels");
    }
    HeadPose pose;
    for (std::size_t c = 0; c < rig.channelCount(); ++c) {
        const Channel& channel = rig.channel(c);
        if (activations[c] == 0.0f) continue;
        const float amount = activations[c] * channel.motion.amount;
        if (channel.kind == ChannelKind::Head) {
            switch (channel.motion.axis) {
                case RigidMotion::Axis::Yaw:
                    pose.yaw_degrees += amount;
                    break;
                case RigidMotion::Axis::Pitch:
                    pose.pitch_degrees += amount;
                    break;
                case RigidMotion::Axis::Roll:
                    pose.roll_degrees += amount;
                    break;
                case RigidMotion::Axis::Forward:
                    pose.forward_cm += amount;
                    break;
            }
        } else if (channel.kind == ChannelKind::Eyes) {
            if (channel.motion.axis == RigidMotion::Axis::Yaw) pose.eye_yaw_degrees += amount;
            if (channel.motion.axis == RigidMotion::Axis::Pitch) pose.eye_pitch_degrees += amount;
        }
    }
    return pose;
}

HeadMotionWeights computeHeadMotionWeights(const Rig& rig, const Mesh& mesh) {
    HeadMotionWeights weights;
    const std::size_t count = mesh.vertexCount();
    const HeadMotion& head = rig.headMotion();
    if (head.present) {
        weights.head.resize(count);
        weights.neck.resize(count);
        for (std::size_t v = 0; v < count; ++v) {
            const glm::vec3& p = mesh.positions[v];
            weights.head[v] = smoothRamp(head.head_blend_start, head.head_blend_end,
                                         glm::dot(p - head.head_pivot, head.blend_axis));
            weights.neck[v] =
                smoothRamp(head.neck_blend_start, head.neck_blend_end, p.y - head.neck_pivot.y);
        }
    }
    const EyeMotion& motion = rig.eyeMotion();
    for (const EyeOfMotion& eye : motion.eyes) {
        const std::string where = "eye_motion." + eye.part;
        const auto part = mesh.partIndex(eye.part);
        if (!part) throw RigError(where + ": the mesh has no part '" + eye.part + "'");
        std::vector<bool> lid_part(mesh.parts.size(), false);
        for (const std::string& name : motion.lid_parts) {
            const auto index = mesh.partIndex(name);
            if (!index) throw RigError(where + ": the mesh has no part '" + name + "'");
            lid_part[*index] = true;
        }
        EyeWeights out;
        glm::vec3 low(std::numeric_limits<float>::max()), high(-std::numeric_limits<float>::max());
        for (std::uint32_t v = 0; v < count; ++v) {
            if (mesh.vertex_part[v] != *part) continue;
            out.eyeball.push_back(v);
            low = glm::min(low, mesh.positions[v]);
            high = glm::max(high, mesh.positions[v]);
        }
        if (out.eyeball.empty()) throw RigError(where + ": the part has no vertices");
        out.centre = 0.5f * (low + high);
        auto checked = [&](const std::string& name) -> const std::vector<int>& {
            const auto& set = landmarkSet(rig, name, where);
            for (int v : set) {
                if (static_cast<std::size_t>(v) >= count)
                    throw RigError(where + ": landmark '" + name + "' lies outside the mesh");
            }
            return set;
        };
        const glm::vec3 inner = meanOf(checked(eye.inner_corner), mesh.positions);
        const glm::vec3 outer = meanOf(checked(eye.outer_corner), mesh.positions);
        out.upper_margin = checked(eye.upper_lid);
        out.lower_margin = checked(eye.lower_lid);
        out.rest_aperture =
            meanOf(out.upper_margin, mesh.positions).y - meanOf(out.lower_margin, mesh.positions).y;
        out.rest_gap = glm::distance(meanOf(out.upper_margin, mesh.positions),
                                     meanOf(out.lower_margin, mesh.positions));
        const glm::vec3 slit = 0.5f * (inner + outer);
        out.slit = slit;
        const float half_width = 0.5f * std::abs(outer.x - inner.x);
        for (std::uint32_t v = 0; v < count; ++v) {
            if (!lid_part[mesh.vertex_part[v]]) continue;
            const glm::vec3& p = mesh.positions[v];
            if (p.z <= out.centre.z) continue;  // lids lie in front of the eyeball's centre
            const float lateral =
                1.0f - smoothRamp(0.5f * half_width, 1.1f * half_width, std::abs(p.x - slit.x));
            if (lateral <= 0.0f) continue;
            const float dy = p.y - slit.y;
            EyeWeights::Lid lid{v, 0.0f, 0.0f};
            if (dy >= 0.0f) {
                lid.upper = lateral * (1.0f - smoothRamp(0.3f * motion.lid_reach_above,
                                                         motion.lid_reach_above, dy));
            } else {
                lid.lower = lateral * (1.0f - smoothRamp(0.3f * motion.lid_reach_below,
                                                         motion.lid_reach_below, -dy));
            }
            if (lid.upper > 0.0f || lid.lower > 0.0f) out.lids.push_back(lid);
        }
        weights.eyes.push_back(std::move(out));
    }
    return weights;
}

float lidClosure(const EyeWeights& eye, std::span<const glm::vec3> positions) {
    if (eye.rest_gap <= 0.0f) return 0.0f;
    const float gap =
        glm::distance(meanOf(eye.upper_margin, positions), meanOf(eye.lower_margin, positions));
    return std::clamp(1.0f - gap / eye.rest_gap, 0.0f, 1.0f);
}

void applyHeadPose(const Rig& rig, const HeadMotionWeights& weights, const HeadPose& pose,
                   std::span<glm::vec3> positions) {
    if (pose.eyesMove()) {
        const EyeMotion& motion = rig.eyeMotion();
        const glm::mat3 eye_rotation = aboutY(pose.eye_yaw_degrees * kRadiansPerDegree) *
                                       aboutX(-pose.eye_pitch_degrees * kRadiansPerDegree);
        const float pitch = pose.eye_pitch_degrees * kRadiansPerDegree;
        for (const EyeWeights& eye : weights.eyes) {
            for (std::uint32_t v : eye.eyeball)
                positions[v] = eye.centre + eye_rotation * (positions[v] - eye.centre);
            if (pitch == 0.0f) continue;
            // How shut the lids are now decides how much the lower lid follows like the upper.
            // Counted fully shut from a fifth open, where the lids already touch at the middle.
            const float aperture =
                meanOf(eye.upper_margin, positions).y - meanOf(eye.lower_margin, positions).y;
            const float closure =
                eye.rest_aperture > 0.0f
                    ? std::clamp((1.0f - aperture / eye.rest_aperture) / 0.8f, 0.0f, 1.0f)
                    : 0.0f;
            const float upper = motion.upper_lid_follow;
            const float lower =
                motion.lower_lid_follow + (upper - motion.lower_lid_follow) * closure;
            // Each lid vertex slides as the slit would on its arc round the eyeball's centre, so
            // two lids at one angle move alike however far in front of the eye each lies.
            const glm::vec3 arm = eye.slit - eye.centre;
            for (const EyeWeights::Lid& lid : eye.lids) {
                const float angle = pitch * (lid.upper * upper + lid.lower * lower);
                positions[lid.vertex] += aboutX(-angle) * arm - arm;
            }
        }
    }
    if (!pose.headMoves() || weights.head.empty()) return;
    const HeadMotion& head = rig.headMotion();
    const float head_share = 1.0f - head.neck_share;
    const glm::mat3 full_head =
        headRotation(pose.yaw_degrees, pose.pitch_degrees, pose.roll_degrees, head_share);
    const glm::mat3 full_neck =
        headRotation(pose.yaw_degrees, pose.pitch_degrees, pose.roll_degrees, head.neck_share);
    for (std::size_t v = 0; v < positions.size(); ++v) {
        const float wh = weights.head[v];
        const float wn = weights.neck[v];
        if (wh == 0.0f && wn == 0.0f) continue;
        glm::vec3 p = positions[v];
        if (wh > 0.0f) {
            const glm::mat3 r = wh == 1.0f ? full_head
                                           : headRotation(pose.yaw_degrees, pose.pitch_degrees,
                                                          pose.roll_degrees, head_share * wh);
            p = head.head_pivot + r * (p - head.head_pivot);
        }
        if (wn > 0.0f) {
            const glm::mat3 r = wn == 1.0f ? full_neck
                                           : headRotation(pose.yaw_degrees, pose.pitch_degrees,
                                                          pose.roll_degrees, head.neck_share * wn);
            p = head.neck_pivot + r * (p - head.neck_pivot);
            p.z += wn * pose.forward_cm;
        }
        positions[v] = p;
    }
}

}  // namespace facsimile::face
