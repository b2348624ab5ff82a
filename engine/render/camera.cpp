#include "render/camera.hpp"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace facsimile::render {

std::optional<ViewPreset> parseViewPreset(std::string_view name) {
    if (name == "front") return ViewPreset::Front;
    if (name == "three-quarter") return ViewPreset::ThreeQuarter;
    if (name == "left") return ViewPreset::Left;
    if (name == "right") return ViewPreset::Right;
    return std::nullopt;
}

OrbitCamera OrbitCamera::preset(ViewPreset view) {
    OrbitCamera camera;
    switch (view) {
        case ViewPreset::Front: break;
        case ViewPreset::ThreeQuarter:
            camera.yaw_degrees = 35.0f;
            camera.pitch_degrees = 6.0f;
            break;
        case ViewPreset::Left: camera.yaw_degrees = 90.0f; break;
        case ViewPreset::Right: camera.yaw_degrees = -90.0f; break;
    }
    return camera;
}

void OrbitCamera::orbit(float d_yaw, float d_pitch) {
    yaw_degrees = std::fmod(yaw_degrees + d_yaw + 540.0f, 360.0f) - 180.0f;
    pitch_degrees = std::clamp(pitch_degrees + d_pitch, -80.0f, 80.0f);
}

// The portrait distance over 4 to twice it: the range `render --zoom` takes (0.5 to 4), so every
// zoom the viewport reaches can be rendered again.
void OrbitCamera::zoom(float factor) {
    const float portrait = OrbitCamera{}.distance;
    distance = std::clamp(distance * factor, portrait / 4.0f, portrait * 2.0f);
}

float OrbitCamera::zoomFactor() const { return OrbitCamera{}.distance / distance; }

glm::vec3 OrbitCamera::eye() const {
    float yaw = glm::radians(yaw_degrees);
    float pitch = glm::radians(pitch_degrees);
    glm::vec3 offset{std::sin(yaw) * std::cos(pitch), std::sin(pitch), std::cos(yaw) * std::cos(pitch)};
    return target + offset * distance;
}

glm::mat4 OrbitCamera::view() const { return glm::lookAt(eye(), target, glm::vec3(0, 1, 0)); }

glm::mat4 OrbitCamera::projection(float aspect) const {
    return glm::perspective(glm::radians(fov_degrees), aspect, 1.0f, 400.0f);
}

}  // namespace facsimile::render
