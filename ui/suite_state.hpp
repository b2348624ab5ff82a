#pragma once
// What the suite's panels share: the face, the current muscle activations, render and camera
// settings and messages for the user. Main thread only; no OpenGL here, so panels that only
// edit state can be tested in a headless ImGui context.

#include <string>
#include <vector>

#include "face/face_model.hpp"
#include "render/camera.hpp"
#include "render/face_renderer.hpp"

namespace facsimile::ui {

struct SuiteState {
    explicit SuiteState(const face::FaceModel& face_model)
        : model(face_model), activations(face_model.rig.channelCount(), 0.0f) {}

    const face::FaceModel& model;
    std::vector<float> activations;  ///< rig order; what the viewport shows
    std::uint64_t pose_version = 1;  ///< bumped on every change so the viewport re-deforms

    render::RenderOptions render_options;
    render::OrbitCamera camera;
    bool symmetry_lock = true;

    std::string status;  ///< last message for the status bar (saves, errors)
    bool status_is_error = false;

    /// Sets one channel, clamped to its range; with the symmetry lock on, its mirror too.
    void setActivation(std::size_t channel, float value);
    void resetActivations();
    void setStatus(std::string message, bool is_error = false);
    /// The mirrored twin of a Left_/Right_ channel, or -1.
    int mirrorOf(std::size_t channel) const;
};

}  // namespace facsimile::ui
