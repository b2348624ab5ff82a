#pragma once
// The face viewport: renders the deformed face into an offscreen target shown as an image,
// with orbit (drag), zoom (wheel), view presets and overlay switches. Needs the GL context the
// suite's window owns; the renderer is created on first draw. The face is drawn again only when
// what it shows changed (the pose, the camera, the overlays, the size): on a software renderer a
// frame of the face costs several times the rest of the suite, and most frames show the same face.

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

    /// The last rendered frame of the viewport (empty before the first draw).
    render::Image lastFrame();

    /// Writes every frame from now on as DIR/frame_00001.png, ... Throws when DIR cannot be made.
    void startRecording(const std::filesystem::path& directory);
    /// Returns how many frames were written.
    int stopRecording();
    bool recording() const { return !record_dir_.empty(); }

    /// How many times the face has been drawn into the target (not once per frame: see above).
    std::uint64_t faceDraws() const { return face_draws_; }

  private:
    void drawToolbar(SuiteState& state);
    std::unique_ptr<render::FaceRenderer> renderer_;
    std::unique_ptr<render::RenderTarget> target_;
    std::uint64_t uploaded_version_ = 0;
    /// What the target holds now; the face is drawn again when the next frame's differs.
    struct DrawnScene {
        std::uint64_t pose_version = 0;
        render::OrbitCamera camera;
        render::RenderOptions options;
        int width = 0, height = 0;
        bool operator==(const DrawnScene&) const = default;
    };
    std::optional<DrawnScene> drawn_;
    std::uint64_t face_draws_ = 0;
    std::vector<glm::vec3> positions_, normals_;
    char capture_path_[512] = "viewport.png";
    std::filesystem::path record_dir_;
    int recorded_frames_ = 0;
};

}  // namespace facsimile::ui
