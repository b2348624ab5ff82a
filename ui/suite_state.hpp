#pragma once
// What the suite's panels share: the face, the current muscle activations, the AU library being
// calibrated, the expression being composed, render and camera settings and messages for the
// user. Main thread only; no OpenGL here, so panels that only edit state can be tested in a
// headless ImGui context.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "face/face_model.hpp"
#include "facs/evaluate.hpp"
#include "facs/shipped_data.hpp"
#include "render/camera.hpp"
#include "render/face_renderer.hpp"

namespace facsimile::ui {

/// A path as a user reads it: relative to the working directory when inside it.
std::string displayPath(const std::filesystem::path& path);

struct SuiteState {
    /// `face_model` must outlive the state. The library starts empty; call openLibrary().
    SuiteState(const face::FaceModel& face_model, facs::ShippedData shipped);

    const face::FaceModel& model;
    facs::ShippedData data;  ///< catalogue, rules, named expressions (read-only)

    std::vector<float> activations;  ///< rig order; what the viewport shows
    std::uint64_t pose_version = 1;  ///< bumped on every change so the viewport re-deforms

    // The AU library being calibrated.
    facs::AuLibrary library;
    std::filesystem::path library_path;
    bool library_dirty = false;

    // The expression composer and what the blender and mixer made of it.
    facs::Expression composed;
    facs::MixerKind mixer = facs::MixerKind::Average;
    bool use_rules = true;
    std::optional<facs::Evaluation> evaluation;

    render::RenderOptions render_options;
    render::OrbitCamera camera;
    bool symmetry_lock = true;

    /// Set by the stream panels: Space plays or pauses; the status bar's connection summary.
    std::function<void()> toggle_playback;
    std::function<std::string()> connection_summary;

    std::string status;  ///< last message for the status bar (saves, errors)
    bool status_is_error = false;

    /// Sets one channel, clamped to its range; with the symmetry lock on, its mirror too.
    void setActivation(std::size_t channel, float value);
    /// Replaces every channel (clamped); `values` is in rig order.
    void setActivations(const std::vector<float>& values);
    void resetActivations();
    void setStatus(std::string message, bool is_error = false);
    /// The mirrored twin of a Left_/Right_ channel, or -1.
    int mirrorOf(std::size_t channel) const;

    /// Loads a library; on failure keeps the current one and reports why. Returns success.
    bool openLibrary(const std::filesystem::path& path);
    /// Saves to `path` (atomically); on failure the old file stays and the reason is reported.
    bool saveLibrary(const std::filesystem::path& path);
    /// Records the current sliders as `key`; reports and returns false on a bad value.
    bool recordFromSliders(const facs::AuKey& key);
    bool deleteUnit(const facs::AuKey& key);
    /// Shows one library entry on the face at `intensity`.
    void previewUnit(const facs::AuKey& key, float intensity);

    /// Replaces the composed expression and, when `live`, shows it on the face; `undoable` makes
    /// it an undo step of its own (a text field typing letter by letter checkpoints once instead).
    void compose(facs::Expression expression, bool live = true, bool undoable = true);
    /// Re-evaluates the composed expression (after a mixer, rules or library change).
    void reevaluate(bool live = true);

    /// The current sliders as channel name -> value, zeros left out.
    std::map<std::string, float> slidersByName() const;

    // Undo and redo over what the user edits: the sliders, the AU library and the composition.
    /// Remembers the current state under `what` before an edit; clears the redo list.
    void checkpoint(std::string what);
    bool undo();
    bool redo();
    bool canUndo() const { return !undo_.empty(); }
    bool canRedo() const { return !redo_.empty(); }
    const std::string& undoLabel() const;
    const std::string& redoLabel() const;

private:
    struct Snapshot {
        std::string what;
        std::vector<float> activations;
        facs::AuLibrary library;
        bool library_dirty = false;
        facs::Expression composed;
    };
    Snapshot snapshot(std::string what) const;
    void restore(const Snapshot& snapshot);
    std::vector<Snapshot> undo_, redo_;
    static constexpr std::size_t kUndoDepth = 200;
};

}  // namespace facsimile::ui
