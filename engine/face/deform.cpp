#include "face/deform.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <limits>
#include <numbers>

namespace facsimile::face {
namespace {

constexpr float kHalfPi = std::numbers::pi_v<float> / 2.0f;

// Waters' radial factor: rises from 0 at the attachment to 1 at fall_start, then falls to 0 at
// fall_end, both along quarter cosines.
float radialFactor(float distance, float fall_start, float fall_end) {
    if (distance < fall_start) return std::cos((1.0f - distance / fall_start) * kHalfPi);
    if (distance <= fall_end)
        return std::cos((distance - fall_start) / (fall_end - fall_start) * kHalfPi);
    return 0.0f;
}

float smoothstep(float edge0, float edge1, float x) {
    float t = std::clamp((x - edge0) / (edge1 - edge0), 0.0f, 1.0f);
    return t * t * (3.0f - 2.0f * t);
}

float maskWeight(MouthMask mask, float jaw_weight) {
    switch (mask) {
        case MouthMask::None:
            return 1.0f;
        case MouthMask::Upper:
            return 1.0f - jaw_weight;
        case MouthMask::Lower:
            return jaw_weight;
    }
    return 1.0f;
}

bool linearInfluence(const LinearMuscle& m, const glm::vec3& p, VertexInfluence& out) {
    glm::vec3 axis = m.head - m.tail;
    glm::vec3 to_vertex = p - m.tail;
    float distance = glm::length(to_vertex);
    if (distance <= 1e-6f || distance > m.fall_end) return false;
    float cos_theta = glm::dot(axis, to_vertex) / (glm::length(axis) * distance);
    float theta = std::acos(std::clamp(cos_theta, -1.0f, 1.0f));
    float zone = glm::radians(m.zone_degrees);
    if (theta > zone) return false;
    float angular = std::cos(theta / zone * kHalfPi);
    float radial = radialFactor(distance, m.fall_start, m.fall_end);
    float amount = m.strength * angular * radial;
    if (amount <= 0.0f) return false;
    // Waters moves the vertex `amount` cm towards the tail per unit of activation. Past a
    // fraction of the way that overtakes the vertices nearer the tail (the radial factor rises
    // from the tail), so the pull saturates as a fraction of the distance to the tail.
    out.toward = -to_vertex;
    out.gain = amount / distance;
    out.saturates = true;
    return true;
}

bool sheetInfluence(const SheetMuscle& m, const glm::vec3& p, VertexInfluence& out) {
    glm::vec3 along_edge = m.edge - m.origin;
    float width = glm::length(along_edge);
    glm::vec3 edge_dir = along_edge / width;
    // Fibres run from the attachment edge into the skin, against the pull.
    glm::vec3 fibre = glm::normalize(-m.pull - glm::dot(-m.pull, edge_dir) * edge_dir);
    glm::vec3 normal = glm::normalize(glm::cross(edge_dir, fibre));
    glm::vec3 rel = p - m.origin;
    float t = glm::dot(rel, fibre);
    float s = glm::dot(rel, edge_dir) - width / 2.0f;
    if (t <= 0.0f || t > m.fall_end || std::abs(s) > width / 2.0f) return false;
    if (std::abs(glm::dot(rel, normal)) > m.depth) return false;
    float radial = radialFactor(t, m.fall_start, m.fall_end);
    float lateral = std::cos(std::abs(s) / (width / 2.0f) * kHalfPi);
    float amount = m.strength * radial * lateral;
    if (amount <= 0.0f) return false;
    out.toward = m.pull * amount;
    return true;
}

// The curved slit's height above the major axis at x along it: the parabola through the centre
// and both slit ends, level beyond them.
float slitHeight(const SphincterMuscle& m, const glm::vec3& minor_axis, float x) {
    const float xs = glm::dot(m.slit_start - m.centre, m.major_axis);
    const float ys = glm::dot(m.slit_start - m.centre, minor_axis);
    const float xe = glm::dot(m.slit_end - m.centre, m.major_axis);
    const float ye = glm::dot(m.slit_end - m.centre, minor_axis);
    const float det = xs * xe * (xs - xe);  // Rig::place checks the ends lie either side
    if (std::abs(det) < 1e-9f) return 0.0f;
    const float a = (ys * xe - ye * xs) / det;
    const float b = (xs * xs * ye - xe * xe * ys) / det;
    const float at = std::clamp(x, std::min(xs, xe), std::max(xs, xe));
    return a * at * at + b * at;
}

bool sphincterInfluence(const SphincterMuscle& m, const glm::vec3& p, VertexInfluence& out) {
    glm::vec3 minor_axis = glm::normalize(glm::cross(m.normal, m.major_axis));
    if (minor_axis.y < 0) minor_axis = -minor_axis;  // "upper" is always towards +y
    glm::vec3 rel = p - m.centre;
    float x = glm::dot(rel, m.major_axis);
    float y = glm::dot(rel, minor_axis);
    if (std::abs(glm::dot(rel, m.normal)) > m.depth) return false;
    float r =
        std::sqrt(x * x / (m.semi_major * m.semi_major) + y * y / (m.semi_minor * m.semi_minor));
    if (r >= 1.0f) return false;
    float falloff = std::cos(r * kHalfPi);
    if (m.mode == SphincterMuscle::Mode::Mouth) {
        // Towards the centre in the ellipse plane, a fraction of the way; pushed forwards.
        out.toward = -(x * m.major_axis + y * minor_axis);
        out.gain = m.strength * falloff;
        out.limit = 1.0f;
        out.push = m.normal * (m.push * falloff);
        return out.gain > 0.0f || m.push != 0.0f;
    }
    // Eye: straight towards the slit, never past it. A curved slit passes through both canthi,
    // so the skin beside an eye's corner closes onto the corner, not onto a line below it.
    if (m.curved_slit) y -= slitHeight(m, minor_axis, x);
    float reach = y >= 0.0f ? m.upper_reach : m.lower_reach;
    if (reach == 0.0f || std::abs(y) < 1e-6f) return false;
    glm::vec3 to_axis = -y * minor_axis;
    if (reach > 0.0f) {
        out.toward = to_axis;  // the whole way to the slit...
        out.gain = reach * falloff / std::abs(y);
        out.limit = 1.0f;  // ...and no further
    } else {
        out.toward = -to_axis / std::abs(y);  // unit, away from the slit
        out.gain = -reach * falloff;
    }
    return true;
}

}  // namespace

float saturatedPull(float pull) {
    if (pull <= kSaturationKnee) return pull;
    const float rest = 1.0f - kSaturationKnee;
    return kSaturationKnee - rest * std::expm1(-(pull - kSaturationKnee) / rest);
}

glm::vec3 displacement(const VertexInfluence& influence, float activation) {
    const float pull = activation * influence.gain;
    const float fraction =
        influence.saturates ? saturatedPull(pull) : std::min(pull, influence.limit);
    return fraction * influence.toward + activation * influence.push;
}

namespace {

// The closed mouth line's height at |x| = ax, flat beyond the first and last samples.
float mouthLineY(const JawRotation& jaw, float ax) {
    const auto& xs = jaw.mouth_line_x;
    const auto& ys = jaw.mouth_line_y;
    if (ax <= xs.front()) return ys.front();
    for (std::size_t i = 1; i < xs.size(); ++i) {
        if (ax <= xs[i]) {
            const float t = (ax - xs[i - 1]) / (xs[i] - xs[i - 1]);
            return ys[i - 1] + t * (ys[i] - ys[i - 1]);
        }
    }
    return ys.back();
}

// The jaw's weight of skin below the closed mouth line, fading towards the ears.
float weightBelowMouthLine(const JawRotation& jaw, const glm::vec3& p) {
    const float ax = std::abs(p.x);
    // Beside the mouth the skin stretches over a longer run, so the ramp widens with |x|.
    const float beyond = smoothstep(jaw.lip_corner_x, jaw.lip_corner_x + jaw.corner_blend, ax);
    const float ramp = jaw.lip_ramp + (jaw.cheek_ramp - jaw.lip_ramp) * beyond;
    const float below = smoothstep(0.0f, ramp, mouthLineY(jaw, ax) - p.y);
    const float lateral = 1.0f - smoothstep(jaw.fade_start_x, jaw.fade_end_x, ax);
    return below * lateral;
}

bool channelMovesPart(const Channel& channel, const Mesh& mesh, std::uint32_t vertex) {
    const std::string& part = mesh.parts[mesh.vertex_part[vertex]].name;
    return std::find(channel.parts.begin(), channel.parts.end(), part) != channel.parts.end();
}

const Channel* findJaw(const Rig& rig) {
    for (const auto& c : rig.channels()) {
        if (c.kind == ChannelKind::Jaw) return &c;
    }
    return nullptr;
}

std::vector<float> computeJawWeights(const Rig& rig, const Mesh& mesh) {
    std::vector<float> weights(mesh.vertexCount(), 0.0f);
    const Channel* jaw = findJaw(rig);
    if (!jaw) return weights;
    for (std::uint32_t v = 0; v < mesh.vertexCount(); ++v) {
        if (channelMovesPart(*jaw, mesh, v)) weights[v] = jawWeight(jaw->jaw, mesh, v);
    }
    return weights;
}

void rotateByJaw(const JawRotation& jaw, float activation, std::span<const float> weights,
                 std::span<glm::vec3> positions) {
    if (activation == 0.0f) return;
    float max_angle = glm::radians(jaw.max_degrees) * activation;
    for (std::size_t v = 0; v < positions.size(); ++v) {
        float w = weights[v];
        if (w <= 0.0f) continue;
        glm::quat rotation = glm::angleAxis(max_angle * w, jaw.axis);
        positions[v] = jaw.pivot + rotation * (positions[v] - jaw.pivot);
    }
}

void followSeam(std::span<const SeamFollower> followers, std::span<const glm::vec3> rest,
                std::span<glm::vec3> positions) {
    for (const SeamFollower& f : followers) {
        glm::vec3 moved{0.0f};
        for (std::size_t k = 0; k < SeamFollower::kAnchors; ++k) {
            moved += f.weights[k] * (positions[f.anchors[k]] - rest[f.anchors[k]]);
        }
        positions[f.vertex] += moved;
    }
}

}  // namespace

std::vector<SeamFollower> computeSeamFollowers(const Rig& rig, const Mesh& mesh) {
    std::vector<SeamFollower> followers;
    const SeamFollowers& spec = rig.followers();
    if (spec.parts.empty()) return followers;
    const std::size_t anchor_part = *mesh.partIndex(spec.anchor_part);
    std::vector<bool> following(mesh.vertexCount(), false);
    for (std::size_t v = 0; v < mesh.vertexCount(); ++v) {
        const std::string& part = mesh.parts[mesh.vertex_part[v]].name;
        following[v] = std::find(spec.parts.begin(), spec.parts.end(), part) != spec.parts.end();
    }
    // The seam: anchor-part vertices that share a triangle with a following vertex.
    std::vector<std::uint32_t> seam;
    std::vector<bool> on_seam(mesh.vertexCount(), false);
    for (const glm::uvec3& t : mesh.triangles) {
        if (!following[t.x] && !following[t.y] && !following[t.z]) continue;
        for (std::uint32_t v : {t.x, t.y, t.z}) {
            if (mesh.vertex_part[v] == anchor_part && !on_seam[v]) {
                on_seam[v] = true;
                seam.push_back(v);
            }
        }
    }
    if (seam.size() < SeamFollower::kAnchors) return followers;
    for (std::uint32_t v = 0; v < mesh.vertexCount(); ++v) {
        if (!following[v]) continue;
        std::array<std::pair<float, std::uint32_t>, SeamFollower::kAnchors> nearest;
        nearest.fill({std::numeric_limits<float>::infinity(), 0});
        for (std::uint32_t a : seam) {
            float d = glm::distance(mesh.positions[v], mesh.positions[a]);
            if (d < nearest.back().first) {
                nearest.back() = {d, a};
                std::sort(nearest.begin(), nearest.end());
            }
        }
        const float fade = 1.0f - smoothstep(0.0f, spec.radius, nearest.front().first);
        if (fade <= 0.0f) continue;
        SeamFollower f;
        f.vertex = v;
        float total = 0.0f;
        for (std::size_t k = 0; k < SeamFollower::kAnchors; ++k) {
            f.anchors[k] = nearest[k].second;
            f.weights[k] = 1.0f / (nearest[k].first * nearest[k].first + 1e-3f);
            total += f.weights[k];
        }
        for (float& w : f.weights) w *= fade / total;
        followers.push_back(f);
    }
    return followers;
}

bool evaluateInfluence(const Channel& channel, const glm::vec3& rest, float jaw_weight,
                       VertexInfluence& out) {
    out = VertexInfluence{};
    float mask = maskWeight(channel.mask, jaw_weight);
    if (mask <= 0.0f) return false;
    bool inside = false;
    switch (channel.kind) {
        case ChannelKind::Linear:
            inside = linearInfluence(channel.linear, rest, out);
            break;
        case ChannelKind::Sheet:
            inside = sheetInfluence(channel.sheet, rest, out);
            break;
        case ChannelKind::Sphincter:
            inside = sphincterInfluence(channel.sphincter, rest, out);
            break;
        case ChannelKind::Jaw:
        case ChannelKind::Head:
        case ChannelKind::Eyes:
            return false;  // rigid movements, not displacement fields
    }
    if (!inside) return false;
    out.toward *= mask;
    out.push *= mask;
    return true;
}

float jawWeight(const JawRotation& jaw, const Mesh& mesh, std::uint32_t vertex) {
    const std::string& part = mesh.parts[mesh.vertex_part[vertex]].name;
    if (auto fixed = jaw.part_weights.find(part); fixed != jaw.part_weights.end())
        return fixed->second;
    auto listed = [vertex](const std::vector<int>& list) {
        return std::find(list.begin(), list.end(), static_cast<int>(vertex)) != list.end();
    };
    const glm::vec3& p = mesh.positions[vertex];
    const float ax = std::abs(p.x);
    // The anchors (the upper inner lip) stay, the followers (the lower) go with the jaw.
    const float weight = listed(jaw.anchor_vertices)   ? 0.0f
                         : listed(jaw.follow_vertices) ? 1.0f
                                                       : weightBelowMouthLine(jaw, p);
    if (jaw.corner_radius <= 0.0f) return weight;
    // Near a lip corner every weight (the lists' too) blends towards the corner's own.
    const float dx = ax - jaw.lip_corner_x;
    const float dy = p.y - mouthLineY(jaw, jaw.lip_corner_x);
    const float near = 1.0f - smoothstep(0.0f, jaw.corner_radius, std::sqrt(dx * dx + dy * dy));
    return weight + (jaw.corner_weight - weight) * near;
}

RigInfluence RigInfluence::build(const Rig& rig, const Mesh& mesh) {
    rig.validateAgainst(mesh);
    RigInfluence influence;
    influence.jaw_weights_ = computeJawWeights(rig, mesh);
    influence.followers_ = computeSeamFollowers(rig, mesh);
    influence.head_motion_ = computeHeadMotionWeights(rig, mesh);
    influence.channels_.resize(rig.channelCount());
    for (std::size_t c = 0; c < rig.channelCount(); ++c) {
        const Channel& channel = rig.channel(c);
        if (channel.kind == ChannelKind::Jaw || channel.kind == ChannelKind::Head ||
            channel.kind == ChannelKind::Eyes)
            continue;
        auto& list = influence.channels_[c];
        for (std::uint32_t v = 0; v < mesh.vertexCount(); ++v) {
            if (!channelMovesPart(channel, mesh, v)) continue;
            VertexInfluence vi;
            if (evaluateInfluence(channel, mesh.positions[v], influence.jaw_weights_[v], vi)) {
                vi.vertex = v;
                list.push_back(vi);
            }
        }
    }
    return influence;
}

std::size_t RigInfluence::totalInfluences() const {
    std::size_t total = 0;
    for (const auto& list : channels_) total += list.size();
    return total;
}

void DeformJob::validate() const {
    if (!mesh) throw DeformError("deform: no mesh");
    if (!rig) throw DeformError("deform: no rig");
    if (!influence) throw DeformError("deform: no precomputed influence");
    if (influence->vertexCount() != mesh->vertexCount() ||
        influence->channelCount() != rig->channelCount()) {
        throw DeformError("deform: the influence was built from another rig or mesh");
    }
    if (activations.size() != rig->channelCount()) {
        throw DeformError("deform: " + std::to_string(activations.size()) + " activations for " +
                          std::to_string(rig->channelCount()) + " channels");
    }
    if (positions.size() != mesh->vertexCount()) {
        throw DeformError("deform: the positions buffer holds " + std::to_string(positions.size()) +
                          " vertices, the mesh has " + std::to_string(mesh->vertexCount()));
    }
    if (!normals.empty() && normals.size() != mesh->vertexCount()) {
        throw DeformError("deform: the normals buffer holds " + std::to_string(normals.size()) +
                          " vertices, the mesh has " + std::to_string(mesh->vertexCount()));
    }
    for (std::size_t c = 0; c < activations.size(); ++c) {
        const Channel& channel = rig->channel(c);
        float value = activations[c];
        if (!std::isfinite(value))
            throw DeformError("deform: " + channel.name + " is not a finite number");
        if (value < channel.min_value || value > channel.max_value) {
            char message[256];
            std::snprintf(message, sizeof message, "deform: %s = %g is outside %g..%g",
                          channel.name.c_str(), static_cast<double>(value),
                          static_cast<double>(channel.min_value),
                          static_cast<double>(channel.max_value));
            throw DeformError(message);
        }
    }
}

void DeformJob::run() const {
    validate();
    std::copy(mesh->positions.begin(), mesh->positions.end(), positions.begin());
    const JawRotation* jaw = nullptr;
    float jaw_activation = 0.0f;
    for (std::size_t c = 0; c < rig->channelCount(); ++c) {
        float activation = activations[c];
        const Channel& channel = rig->channel(c);
        if (channel.kind == ChannelKind::Jaw) {
            jaw = &channel.jaw;  // the last jaw channel wins; a rig normally has one
            jaw_activation = activation;
            continue;
        }
        if (activation == 0.0f) continue;
        for (const auto& vi : influence->channel(c))
            positions[vi.vertex] += displacement(vi, activation);
    }
    if (jaw) rotateByJaw(*jaw, jaw_activation, influence->jawWeights(), positions);
    followSeam(influence->followers(), mesh->positions, positions);
    applyHeadPose(*rig, influence->headMotion(), headPoseOf(*rig, activations), positions);
    if (!normals.empty()) computeNormals(positions, mesh->triangles, normals);
}

void DeformJob::runReference() const {
    validate();
    std::copy(mesh->positions.begin(), mesh->positions.end(), positions.begin());
    std::vector<float> jaw_weights = computeJawWeights(*rig, *mesh);
    const JawRotation* jaw = nullptr;
    float jaw_activation = 0.0f;
    for (std::size_t c = 0; c < rig->channelCount(); ++c) {
        const Channel& channel = rig->channel(c);
        if (channel.kind == ChannelKind::Jaw) {
            jaw = &channel.jaw;
            jaw_activation = activations[c];
            continue;
        }
        if (activations[c] == 0.0f) continue;
        for (std::uint32_t v = 0; v < mesh->vertexCount(); ++v) {
            VertexInfluence vi;
            if (channelMovesPart(channel, *mesh, v) &&
                evaluateInfluence(channel, mesh->positions[v], jaw_weights[v], vi)) {
                positions[v] += displacement(vi, activations[c]);
            }
        }
    }
    if (jaw) rotateByJaw(*jaw, jaw_activation, jaw_weights, positions);
    followSeam(computeSeamFollowers(*rig, *mesh), mesh->positions, positions);
    applyHeadPose(*rig, computeHeadMotionWeights(*rig, *mesh), headPoseOf(*rig, activations),
                  positions);
    if (!normals.empty()) computeNormals(positions, mesh->triangles, normals);
}

std::vector<float> activationsByName(const Rig& rig,
                                     const std::vector<std::pair<std::string, float>>& named) {
    std::vector<float> values(rig.channelCount(), 0.0f);
    for (const auto& [name, value] : named) {
        auto index = rig.channelIndex(name);
        if (!index)
            throw DeformError("there is no channel named '" + name +
                              "' (facsimile rig lists them)");
        values[*index] = value;
    }
    return values;
}

}  // namespace facsimile::face
