#include "face/occlusion.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <glm/geometric.hpp>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace facsimile::face {
namespace {

struct Box {
    glm::vec3 low{std::numeric_limits<float>::infinity()};
    glm::vec3 high{-std::numeric_limits<float>::infinity()};
    void add(const glm::vec3& p) {
        low = glm::min(low, p);
        high = glm::max(high, p);
    }
};

// A bounding-volume hierarchy over the triangles: nodes split at the median centroid of their
// longest axis; a leaf holds up to kLeafSize triangles, `first` indexing into `order`.
struct Node {
    Box box;
    std::uint32_t first = 0, count = 0;  // a leaf when count > 0
    std::uint32_t left = 0, right = 0;
};

constexpr std::uint32_t kLeafSize = 4;
constexpr std::size_t kStackSize = 128;

class Hierarchy {
  public:
    Hierarchy(std::span<const glm::vec3> positions, std::span<const glm::uvec3> triangles)
        : positions_(positions), triangles_(triangles), order_(triangles.size()) {
        for (std::uint32_t t = 0; t < order_.size(); ++t) order_[t] = t;
        centroids_.reserve(triangles.size());
        for (const glm::uvec3& t : triangles)
            centroids_.push_back((positions[t.x] + positions[t.y] + positions[t.z]) / 3.0f);
        nodes_.reserve(2 * triangles.size() / kLeafSize + 1);
        if (!triangles.empty()) build(0, static_cast<std::uint32_t>(order_.size()), 1);
    }

    // Distance to the nearest triangle the ray meets within `reach`, or a negative value.
    float nearestHit(const glm::vec3& origin, const glm::vec3& direction, float reach) const {
        if (nodes_.empty()) return -1.0f;
        const glm::vec3 inverse = 1.0f / direction;
        float nearest = reach;
        bool hit = false;
        // At most two entries a level (build keeps the tree within kStackSize / 2 levels).
        std::array<std::uint32_t, kStackSize> stack{};
        std::size_t depth = 0;
        stack[depth++] = 0;
        while (depth > 0) {
            const Node& node = nodes_[stack[--depth]];
            if (meetsBox(node.box, origin, inverse, nearest) < 0.0f) continue;
            if (node.count > 0) {
                for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
                    const float d = meetsTriangle(triangles_[order_[i]], origin, direction);
                    if (d > 0.0f && d < nearest) {
                        nearest = d;
                        hit = true;
                    }
                }
            } else {
                // The nearer child is searched first, so its hits prune the farther one.
                const float left = meetsBox(nodes_[node.left].box, origin, inverse, nearest);
                const float right = meetsBox(nodes_[node.right].box, origin, inverse, nearest);
                const bool left_first = left >= 0.0f && (right < 0.0f || left <= right);
                const std::uint32_t first = left_first ? node.left : node.right;
                const std::uint32_t second = left_first ? node.right : node.left;
                if ((left_first ? right : left) >= 0.0f) stack[depth++] = second;
                if ((left_first ? left : right) >= 0.0f) stack[depth++] = first;
            }
        }
        return hit ? nearest : -1.0f;
    }

  private:
    // `level` counts from 1 at the root. Median splits halve the triangles a level, so a tree
    // deeper than the traversal stack holds (two entries a level) would need about 2^60 of them.
    std::uint32_t build(std::uint32_t first, std::uint32_t count, std::size_t level) {
        if (2 * level > kStackSize)
            throw std::length_error("ambient occlusion: the mesh is too large");
        const auto index = static_cast<std::uint32_t>(nodes_.size());
        nodes_.emplace_back();
        Box box, centres;
        for (std::uint32_t i = first; i < first + count; ++i) {
            const glm::uvec3& t = triangles_[order_[i]];
            box.add(positions_[t.x]);
            box.add(positions_[t.y]);
            box.add(positions_[t.z]);
            centres.add(centroids_[order_[i]]);
        }
        nodes_[index].box = box;
        if (count <= kLeafSize) {
            nodes_[index].first = first;
            nodes_[index].count = count;
            return index;
        }
        const glm::vec3 extent = centres.high - centres.low;
        const int axis =
            extent.x >= extent.y && extent.x >= extent.z ? 0 : (extent.y >= extent.z ? 1 : 2);
        const std::uint32_t half = count / 2;
        std::nth_element(order_.begin() + first, order_.begin() + first + half,
                         order_.begin() + first + count, [&](std::uint32_t a, std::uint32_t b) {
                             if (centroids_[a][axis] != centroids_[b][axis])
                                 return centroids_[a][axis] < centroids_[b][axis];
                             return a < b;
                         });
        const std::uint32_t left = build(first, half, level + 1);
        const std::uint32_t right = build(first + half, count - half, level + 1);
        nodes_[index].left = left;
        nodes_[index].right = right;
        return index;
    }

    // Where the ray enters the box within `reach` (0 when it starts inside), or -1.
    static float meetsBox(const Box& box, const glm::vec3& origin, const glm::vec3& inverse,
                          float reach) {
        float near = 0.0f, far = reach;
        for (int a = 0; a < 3; ++a) {
            float t0 = (box.low[a] - origin[a]) * inverse[a];
            float t1 = (box.high[a] - origin[a]) * inverse[a];
            if (t0 > t1) std::swap(t0, t1);
            near = std::max(near, t0);
            far = std::min(far, t1);
            if (near > far) return -1.0f;
        }
        return near;
    }

    // Möller-Trumbore, both sides: a ray leaving the skin may meet a lid from behind.
    float meetsTriangle(const glm::uvec3& t, const glm::vec3& origin,
                        const glm::vec3& direction) const {
        const glm::vec3& a = positions_[t.x];
        const glm::vec3 edge1 = positions_[t.y] - a, edge2 = positions_[t.z] - a;
        const glm::vec3 p = glm::cross(direction, edge2);
        const float det = glm::dot(edge1, p);
        if (std::abs(det) < 1e-12f) return -1.0f;
        const float inverse = 1.0f / det;
        const glm::vec3 s = origin - a;
        const float u = glm::dot(s, p) * inverse;
        if (u < 0.0f || u > 1.0f) return -1.0f;
        const glm::vec3 q = glm::cross(s, edge1);
        const float v = glm::dot(direction, q) * inverse;
        if (v < 0.0f || u + v > 1.0f) return -1.0f;
        return glm::dot(edge2, q) * inverse;
    }

    std::span<const glm::vec3> positions_;
    std::span<const glm::uvec3> triangles_;
    std::vector<std::uint32_t> order_;
    std::vector<glm::vec3> centroids_;
    std::vector<Node> nodes_;
};

// Directions over the hemisphere round +z, cosine-weighted: a Fibonacci spiral on the unit disc
// lifted onto the hemisphere (Malley's method), so each ray stands for an equal share of light.
std::vector<glm::vec3> hemisphere(int count) {
    std::vector<glm::vec3> directions;
    const float golden = std::numbers::pi_v<float> * (3.0f - std::sqrt(5.0f));
    for (int i = 0; i < count; ++i) {
        const float r = std::sqrt((static_cast<float>(i) + 0.5f) / static_cast<float>(count));
        const float angle = golden * static_cast<float>(i);
        const float x = r * std::cos(angle), y = r * std::sin(angle);
        directions.emplace_back(x, y, std::sqrt(std::max(0.0f, 1.0f - x * x - y * y)));
    }
    return directions;
}

}  // namespace

std::vector<float> ambientOcclusion(std::span<const glm::vec3> positions,
                                    std::span<const glm::vec3> normals,
                                    std::span<const glm::uvec3> triangles,
                                    std::span<const std::uint32_t> receivers,
                                    const OcclusionSettings& settings) {
    if (normals.size() != positions.size())
        throw std::invalid_argument("ambient occlusion: one normal a vertex is needed");
    for (const glm::uvec3& t : triangles) {
        if (t.x >= positions.size() || t.y >= positions.size() || t.z >= positions.size())
            throw std::invalid_argument(
                "ambient occlusion: a triangle names a vertex that is not there");
    }
    for (std::uint32_t v : receivers) {
        if (v >= positions.size())
            throw std::invalid_argument(
                "ambient occlusion: a receiver names a vertex that is not there");
    }
    std::vector<float> open(positions.size(), 1.0f);
    if (settings.rays <= 0 || settings.reach_cm <= 0.0f) return open;
    const Hierarchy hierarchy(positions, triangles);
    const std::vector<glm::vec3> directions = hemisphere(settings.rays);
    // Rays start a little off the surface so they do not meet the vertex's own triangles.
    const float lift = settings.reach_cm * 1e-3f;
    for (std::uint32_t v : receivers) {
        const glm::vec3 n =
            glm::length(normals[v]) > 0.0f ? glm::normalize(normals[v]) : glm::vec3(0, 0, 1);
        // A frame round the normal (Frisvad's branch-free basis).
        const float sign = n.z >= 0.0f ? 1.0f : -1.0f;
        const float a = -1.0f / (sign + n.z), b = n.x * n.y * a;
        const glm::vec3 tangent(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
        const glm::vec3 bitangent(b, sign + n.y * n.y * a, -n.y);
        const glm::vec3 origin = positions[v] + n * lift;
        float hidden = 0.0f;
        for (const glm::vec3& d : directions) {
            const glm::vec3 ray = d.x * tangent + d.y * bitangent + d.z * n;
            const float distance = hierarchy.nearestHit(origin, ray, settings.reach_cm);
            if (distance > 0.0f) hidden += 1.0f - distance / settings.reach_cm;
        }
        open[v] = 1.0f - hidden / static_cast<float>(directions.size());
    }
    return open;
}

}  // namespace facsimile::face
