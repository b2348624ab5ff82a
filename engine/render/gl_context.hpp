#pragma once
// An OpenGL 3.3 core context with no window, through EGL: Mesa's surfaceless platform first
// (works with no display at all), then the default EGL display.

#include <memory>
#include <stdexcept>
#include <string>

namespace facsimile::render {

class ContextError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

class OffscreenContext {
public:
    /// Creates the context and makes it current on the calling thread. Throws ContextError
    /// saying which step failed.
    OffscreenContext();
    ~OffscreenContext();
    OffscreenContext(const OffscreenContext&) = delete;
    OffscreenContext& operator=(const OffscreenContext&) = delete;

    /// GL_RENDERER of the context, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)".
    std::string renderer() const;

private:
    struct State;
    std::unique_ptr<State> state_;
};

}  // namespace facsimile::render
