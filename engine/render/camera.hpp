#pragma once
// An orbit camera around the face: pure maths, no OpenGL.

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <optional>
#include <string_view>

namespace facsimile::render {

enum class ViewPreset { Front, ThreeQuarter, Left, Right };

/// Parses "front", "three-quarter", "left" or "right" (the subject's left and right).
std::optional<ViewPreset> parseViewPreset(std::string_view name);

struct OrbitCamera {
    glm::vec3 target{0.0f, 0.2f, -1.5f};  ///< between the face and the middle of the head, cm
    float yaw_degrees = 0.0f;             ///< 0 looks at the face; +90 from the subject's left
    float pitch_degrees = 0.0f;           ///< + looks from above
    float distance = 64.0f;               ///< cm from the target: head and neck in a portrait
    float fov_degrees = 30.0f;

    bool operator==(const OrbitCamera&) const = default;

    static OrbitCamera preset(ViewPreset view);
    void orbit(float d_yaw, float d_pitch);
    void zoom(float factor);  ///< distance *= factor, within a quarter to twice the portrait's
    /// How much closer than the portrait framing: `render --zoom`'s value (1 at the portrait).
    float zoomFactor() const;

    glm::vec3 eye() const;
    glm::mat4 view() const;
    glm::mat4 projection(float aspect) const;
};

}  // namespace facsimile::render
