#pragma once
// Renders faces to images with no window: an EGL context, the face renderer and a target.
// Used by `facsimile render`, batch stimulus rendering and the image tests. Single-threaded:
// create, use and destroy it on one thread.

#include <span>

#include "face/face_model.hpp"
#include "render/face_renderer.hpp"
#include "render/gl_context.hpp"
#include "render/image_io.hpp"
#include "render/render_target.hpp"

namespace facsimile::render {

class OffscreenRenderer {
public:
    /// `model` must outlive this object. Throws ContextError when no OpenGL context can be had.
    explicit OffscreenRenderer(const face::FaceModel& model);

    /// Deforms the face with `activations` (rig order) and renders it. Throws DeformError for
    /// bad activations.
    Image render(std::span<const float> activations, const OrbitCamera& camera, const RenderOptions& options,
                 int width, int height);
    /// The same frame without reading it back: deforms, draws, resolves and waits for the GPU
    /// (glFinish). What a display loop pays per frame; for benchmarks.
    void draw(std::span<const float> activations, const OrbitCamera& camera, const RenderOptions& options,
              int width, int height);

    std::string rendererName() const { return context_.renderer(); }

private:
    void drawFrame(std::span<const float> activations, const OrbitCamera& camera, const RenderOptions& options,
                   int width, int height);

    const face::FaceModel& model_;
    OffscreenContext context_;
    FaceRenderer renderer_;
    RenderTarget target_;
    std::vector<glm::vec3> positions_, normals_;
};

}  // namespace facsimile::render
