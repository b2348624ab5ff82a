#pragma once
// Draws the face with smooth shading from per-frame normals, a skin material and three lights,
// plus optional ambient occlusion and overlays: wireframe, the rig's muscles, and an influence
// heat map.
//
// Needs a current OpenGL 3.3 core context for its whole life; owns its GL objects. Call
// setPose() whenever the deformed positions change, then draw() into a bound target.

#include <cstdint>
#include <filesystem>
#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <memory>
#include <span>
#include <utility>
#include <vector>

#include "face/face_model.hpp"
#include "render/camera.hpp"

namespace facsimile::render {

struct RenderOptions {
    bool wireframe = false;
    bool muscle_overlay = false;
    bool heat_map = false;  ///< tint by the selected channel's influence
    /// Shade hollows by how much of the sky the head hides from them (ambient occlusion of the
    /// rest shape): sockets, nostrils, the lips' meeting line and the fold under the jaw darken.
    /// Worked out the first time it is drawn (a few hundred milliseconds), then free.
    bool ambient_occlusion = false;
    /// The key light casts soft shadows (a shadow map drawn each frame): the nose's on the
    /// cheek, the brows' into the sockets, the lids' on the eyes, the chin's on the neck.
    bool key_shadows = false;
    int selected_channel = -1;  ///< rig index; highlighted in the overlay, used by the heat map
    glm::vec3 background_top{0.23f, 0.25f, 0.29f};
    glm::vec3 background_bottom{0.09f, 0.10f, 0.12f};

    bool operator==(const RenderOptions&) const = default;
};

class FaceRenderer {
  public:
    /// `model` must outlive the renderer. Throws std::runtime_error when a shader fails to
    /// compile or the skin texture cannot be read (the message names it).
    explicit FaceRenderer(const face::FaceModel& model);
    ~FaceRenderer();
    FaceRenderer(const FaceRenderer&) = delete;
    FaceRenderer& operator=(const FaceRenderer&) = delete;

    /// Uploads deformed positions and normals (one per mesh vertex) and, when `activations` holds
    /// one value per rig channel, the wrinkle weights they give; empty activations show no creases.
    void setPose(std::span<const glm::vec3> positions, std::span<const glm::vec3> normals,
                 std::span<const float> activations = {});
    /// Draws into the currently bound framebuffer of `width` x `height` pixels.
    void draw(const OrbitCamera& camera, const RenderOptions& options, int width, int height);

    /// Per-vertex influence of a channel at activation 1, normalised to 0..1 (for the heat map).
    static std::vector<float> influenceMagnitudes(const face::FaceModel& model, int channel);

  private:
    struct Gl;
    const face::FaceModel& model_;
    std::unique_ptr<Gl> gl_;
    int heat_channel_ = -2;
    std::vector<glm::vec3> positions_;
    std::vector<float> wrinkle_weights_;              ///< left, right per rig wrinkle layer
    std::vector<std::uint32_t> occlusion_receivers_;  ///< vertices that take ambient occlusion
    bool occlusion_ready_ = false;                    ///< their values are in the GL buffer

    /// Each eye of the rig and the half of the skin texture its lids lie in (0 the subject's
    /// right, u < 0.5; 1 the left), and how far its shut lids' lashes show this frame, per half.
    std::vector<std::pair<std::size_t, int>> lash_eyes_;
    float shut_lashes_[2] = {0.0f, 0.0f};

    glm::vec3 pose_centre_{0.0f};  ///< the posed mesh's bounding box: the shadow map's frame
    float pose_radius_ = 0.0f;

    void ensureOcclusion();
    /// What the face shader needs of this frame's shadow map.
    struct ShadowFrame {
        glm::mat4 world_to_map{1.0f};   ///< world -> the map's coordinates and depth (0..1)
        float normal_offset_cm = 0.0f;  ///< how far out along the normal a lookup starts
        float softness = 0.0f;          ///< the penumbra's radius in map units
    };
    /// Draws the key light's depth into the shadow map.
    ShadowFrame drawShadowMap(const glm::mat4& view);
};

}  // namespace facsimile::render
