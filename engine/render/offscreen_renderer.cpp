#include "render/offscreen_renderer.hpp"

#include <epoxy/gl.h>

namespace facsimile::render {

OffscreenRenderer::OffscreenRenderer(const face::FaceModel& model)
    : model_(model), context_(), renderer_(model) {}

Image OffscreenRenderer::render(std::span<const float> activations, const OrbitCamera& camera,
                                const RenderOptions& options, int width, int height) {
    drawFrame(activations, camera, options, width, height);
    return Image{target_.width(), target_.height(), target_.readPixels()};
}

void OffscreenRenderer::draw(std::span<const float> activations, const OrbitCamera& camera,
                             const RenderOptions& options, int width, int height) {
    drawFrame(activations, camera, options, width, height);
    glFinish();
}

void OffscreenRenderer::drawFrame(std::span<const float> activations, const OrbitCamera& camera,
                                  const RenderOptions& options, int width, int height) {
    model_.deform(activations, positions_, normals_);
    renderer_.setPose(positions_, normals_, activations);
    target_.resize(width, height);
    target_.bind();
    renderer_.draw(camera, options, target_.width(), target_.height());
    target_.resolve();
}

}  // namespace facsimile::render
