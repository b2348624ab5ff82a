#pragma once
// An offscreen colour+depth target, multisampled (4x by default) and resolved into a texture that
// the GUI shows and the capture code reads back, or drawn straight into that texture when made
// with 0 samples (a software rasteriser draws it in about half the time: no samples to write and
// resolve). Needs a current OpenGL 3.3 context; not copyable.

#include <cstdint>
#include <vector>

namespace facsimile::render {

class RenderTarget {
public:
    static constexpr int kDefaultSamples = 4;
    /// `samples` 0 draws without multisampling; otherwise the count asked of the driver.
    explicit RenderTarget(int samples = kDefaultSamples) : samples_(samples) {}
    ~RenderTarget();
    RenderTarget(const RenderTarget&) = delete;
    RenderTarget& operator=(const RenderTarget&) = delete;

    /// (Re)allocates when the size changes. Sizes are clamped to at least 1x1.
    void resize(int width, int height);
    /// Binds the framebuffer drawn into and sets the viewport to the whole target.
    void bind();
    /// Resolves the samples into the texture (nothing to do without multisampling).
    void resolve();
    /// Reads the resolved image as tightly packed RGBA rows, top row first.
    std::vector<std::uint8_t> readPixels();

    unsigned texture() const { return resolved_texture_; }
    int width() const { return width_; }
    int height() const { return height_; }

private:
    void release();
    int samples_ = kDefaultSamples;
    int width_ = 0;
    int height_ = 0;
    unsigned msaa_fbo_ = 0, msaa_colour_ = 0, depth_ = 0;
    unsigned resolved_fbo_ = 0, resolved_texture_ = 0;
};

}  // namespace facsimile::render
