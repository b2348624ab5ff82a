#pragma once
// The face viewport: renders the deformed face into an offscreen target shown as an image,
// with orbit (drag), zoom (wheel), view presets and overlay switches. Needs the GL context the
// suite's window owns; the renderer is created on first draw. The face is drawn again only when
// what it shows changed (the pose, the camera, the overlays, the size): on a software renderer a
// frame of the face costs several times the rest of the suite, and most frames show the same face.
// While it changes every frame (a stream playing, a slider or the camera dragged) it is drawn
// quickly: without multisampling, at three quarters of the viewport's size, stretched to fill it.
// The first frame it holds still, it is drawn once more, full size with 4x multisampling, so a face
// at rest always shows sharp, smooth edges. Frames recorded to PNG are always the full drawing.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "render/face_renderer.hpp"
#include "render/image_io.hpp"
#include "render/render_target.hpp"
#include "ui/panel.hpp"

namespace facsimile::ui {

class ViewportPanel : public Panel {
  public:
    ViewportPanel();
    ~ViewportPanel() override;
    const char* title() const override { return "Viewport"; }
    void draw(SuiteState& state) override;

    /// The last frame of the viewport, always the full drawing: a face shown moving (in its quick
    /// drawing) is drawn full size first. Empty before the first draw. For captures.
    render::Image lastFrame();
    /// What the viewport shows now: the quick drawing while the face moves.
    render::Image shownFrame();

    /// Writes every frame from now on as DIR/frame_00001.png, ... Throws when DIR cannot be made.
    void startRecording(const std::filesystem::path& directory);
    /// Returns how many frames were written.
    int stopRecording();
    bool recording() const { return !record_dir_.empty(); }

    /// How many times the face has been drawn (not once per frame: see above), and how many of
    /// those draws were the quick ones made while it moved.
    std::uint64_t faceDraws() const { return face_draws_; }
    std::uint64_t quickFaceDraws() const { return quick_face_draws_; }

  private:
    struct DrawnScene {
        std::uint64_t pose_version = 0;
        render::OrbitCamera camera;
        render::RenderOptions options;
        int width = 0, height = 0;
        bool operator==(const DrawnScene&) const = default;
    };
    void drawToolbar(SuiteState& state);
    /// Draws `scene` (whose pose the renderer holds) quickly or in full, and shows it.
    void drawScene(const DrawnScene& scene, bool quick);
    std::unique_ptr<render::FaceRenderer> renderer_;
    /// The face at rest (full size, 4x multisampled) and in motion (the quick drawing); `shown_`
    /// is the one the viewport shows.
    std::unique_ptr<render::RenderTarget> settled_target_, moving_target_;
    render::RenderTarget* shown_ = nullptr;
    std::uint64_t uploaded_version_ = 0;
    /// What each target holds; the face is drawn again when the frame's scene differs from both.
    std::optional<DrawnScene> settled_drawn_, moving_drawn_;
    /// The scene of the previous frame: one that has not changed since then is at rest.
    std::optional<DrawnScene> previous_scene_;
    std::uint64_t face_draws_ = 0, quick_face_draws_ = 0;
    std::vector<glm::vec3> positions_, normals_;
    char capture_path_[512] = "viewport.png";
    std::filesystem::path record_dir_;
    int recorded_frames_ = 0;
};

}  // namespace facsimile::ui
