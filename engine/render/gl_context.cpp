#include "render/gl_context.hpp"

#include <epoxy/egl.h>
#include <epoxy/gl.h>

namespace facsimile::render {

struct OffscreenContext::State {
    EGLDisplay display = EGL_NO_DISPLAY;
    EGLContext context = EGL_NO_CONTEXT;
};

namespace {

EGLDisplay openDisplay() {
    if (epoxy_has_egl_extension(EGL_NO_DISPLAY, "EGL_MESA_platform_surfaceless")) {
        EGLDisplay display = eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
        if (display != EGL_NO_DISPLAY && eglInitialize(display, nullptr, nullptr)) return display;
    }
    EGLDisplay display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
    if (display != EGL_NO_DISPLAY && eglInitialize(display, nullptr, nullptr)) return display;
    throw ContextError("offscreen rendering: no EGL display could be initialised (is Mesa's libegl-mesa0 installed?)");
}

}  // namespace

OffscreenContext::OffscreenContext() : state_(std::make_unique<State>()) {
    state_->display = openDisplay();
    if (!eglBindAPI(EGL_OPENGL_API)) throw ContextError("offscreen rendering: EGL cannot bind desktop OpenGL");
    // Surfaceless displays offer configs with no surface type at all; ask for none.
    const EGLint config_attributes[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, 0, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint count = 0;
    if (!eglChooseConfig(state_->display, config_attributes, &config, 1, &count) || count == 0) {
        throw ContextError("offscreen rendering: EGL has no OpenGL configuration");
    }
    const EGLint context_attributes[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 3,
                                         EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                         EGL_NONE};
    state_->context = eglCreateContext(state_->display, config, EGL_NO_CONTEXT, context_attributes);
    if (state_->context == EGL_NO_CONTEXT) {
        throw ContextError("offscreen rendering: EGL could not create an OpenGL 3.3 core context");
    }
    if (!eglMakeCurrent(state_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, state_->context)) {
        throw ContextError("offscreen rendering: the OpenGL context cannot be made current without a surface");
    }
}

OffscreenContext::~OffscreenContext() {
    if (state_->display != EGL_NO_DISPLAY) {
        eglMakeCurrent(state_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        if (state_->context != EGL_NO_CONTEXT) eglDestroyContext(state_->display, state_->context);
        eglTerminate(state_->display);
    }
}

std::string OffscreenContext::renderer() const {
    const auto* text = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    return text ? text : "unknown";
}

}  // namespace facsimile::render
