#pragma once
// Ambient occlusion of a still mesh, one value a vertex: how much of the sky round a vertex the
// mesh itself hides. Eye sockets, the nostrils, the corners of the mouth, the fold under the chin
// and behind the ears are darker under a sky than an open cheek, and a face lit without that
// looks like a mask. Worked out once on the rest shape; the renderer carries it with the vertices
// as the face moves (a standard approximation: the creases that matter stay where they are).

#include <cstdint>
#include <glm/vec3.hpp>
#include <span>
#include <vector>

namespace facsimile::face {

struct OcclusionSettings {
    int rays = 64;  ///< directions sampled round each vertex's normal
    /// Surfaces further away than this hide nothing: a face lit in a room is shaded by its own
    /// hollows (sockets, nostrils, the fold under the jaw), not by the far side of its head.
    float reach_cm = 8.0f;
};

/// For each vertex in `receivers` (indices into `positions`), the share of a cosine-weighted
/// hemisphere round its normal left open by `triangles` (0 enclosed, 1 open); a surface at distance
/// d hides a ray by 1 - d / reach. Every other vertex gets 1. Throws std::invalid_argument when
/// `normals` does not match `positions` or a triangle or receiver names a vertex that is not there.
/// Deterministic: the same mesh gives the same values on every machine of the same float model.
std::vector<float> ambientOcclusion(std::span<const glm::vec3> positions,
                                    std::span<const glm::vec3> normals,
                                    std::span<const glm::uvec3> triangles,
                                    std::span<const std::uint32_t> receivers,
                                    const OcclusionSettings& settings = {});

}  // namespace facsimile::face
