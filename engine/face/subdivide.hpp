#pragma once
// Midpoint subdivision of the face mesh, for measuring how deformation scales with mesh size:
// each level splits every triangle into four at its edge midpoints (4x the triangles). The
// surface stays where it was (new vertices lie on the old edges), so a rig built for the original
// mesh still fits: vertices keep their indices, landmarks and the jaw's vertex lists stay valid,
// and a rig's influence can be precomputed on the result (RigInfluence::build).

#include "face/mesh.hpp"

namespace facsimile::face {

/// `mesh` subdivided `levels` times (0 returns a copy). Original vertices come first with their
/// indices; each new vertex takes the mean of its edge's ends (position, colour, UV; untextured
/// when either end is) and the part of the first triangle that split the edge. Triangle t's
/// four children are 4t..4t+3 and keep its part. Throws MeshError when the result would exceed
/// 2^32 vertices or levels is outside 0..4.
Mesh subdivide(const Mesh& mesh, int levels);

}  // namespace facsimile::face
