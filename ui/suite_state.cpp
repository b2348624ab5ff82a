#include "ui/suite_state.hpp"

#include <algorithm>

namespace facsimile::ui {

std::string displayPath(const std::filesystem::path& path) {
    std::error_code error;
    auto absolute = std::filesystem::absolute(path, error);
    auto cwd = std::filesystem::current_path(error);
    if (!error) {
        auto relative = absolute.lexically_relative(cwd);
        if (!relative.empty() && *relative.begin() != "..") return relative.string();
    }
    return path.string();
}

SuiteState::SuiteState(const face::FaceModel& face_model, facs::ShippedData shipped)
    : model(face_model),
      data(std::move(shipped)),
      activations(face_model.rig.channelCount(), 0.0f),
      library(facs::fromRig(face_model.rig)) {}

int SuiteState::mirrorOf(std::size_t channel) const {
    const std::string& name = model.rig.channel(channel).name;
    std::string twin;
    if (name.rfind("Left_", 0) == 0) twin = "Right_" + name.substr(5);
    if (name.rfind("Right_", 0) == 0) twin = "Left_" + name.substr(6);
    if (twin.empty()) return -1;
    auto index = model.rig.channelIndex(twin);
    return index ? static_cast<int>(*index) : -1;
}

void SuiteState::setActivation(std::size_t channel, float value) {
    const auto& c = model.rig.channel(channel);
    value = std::clamp(value, c.min_value, c.max_value);
    activations[channel] = value;
    if (symmetry_lock) {
        if (int twin = mirrorOf(channel); twin >= 0) activations[static_cast<std::size_t>(twin)] = value;
    }
    ++pose_version;
}

void SuiteState::setActivations(const std::vector<float>& values) {
    for (std::size_t c = 0; c < activations.size() && c < values.size(); ++c) {
        const auto& channel = model.rig.channel(c);
        activations[c] = std::clamp(values[c], channel.min_value, channel.max_value);
    }
    ++pose_version;
}

void SuiteState::resetActivations() {
    std::fill(activations.begin(), activations.end(), 0.0f);
    ++pose_version;
}

void SuiteState::setStatus(std::string message, bool is_error) {
    status = std::move(message);
    status_is_error = is_error;
}

std::map<std::string, float> SuiteState::slidersByName() const {
    std::map<std::string, float> muscles;
    for (std::size_t c = 0; c < activations.size(); ++c) {
        if (activations[c] != 0.0f) muscles[model.rig.channel(c).name] = activations[c];
    }
    return muscles;
}

bool SuiteState::openLibrary(const std::filesystem::path& path) {
    try {
        library = facs::AuLibrary::load(path, facs::fromRig(model.rig));
        library_path = path;
        library_dirty = false;
        setStatus("Opened " + displayPath(path) + " (" + std::to_string(library.size()) + " AUs)");
        reevaluate(false);
        return true;
    } catch (const std::exception& e) {
        setStatus(e.what(), true);
        return false;
    }
}

bool SuiteState::saveLibrary(const std::filesystem::path& path) {
    try {
        library.save(path);
        library_path = path;
        library_dirty = false;
        setStatus("Saved " + std::to_string(library.size()) + " AUs to " + displayPath(path));
        return true;
    } catch (const std::exception& e) {
        setStatus(e.what(), true);
        return false;
    }
}

bool SuiteState::recordFromSliders(const facs::AuKey& key) {
    auto muscles = slidersByName();
    if (muscles.empty()) {
        setStatus("Nothing to record: every muscle is at 0. Move the sliders first.", true);
        return false;
    }
    Snapshot before = snapshot("record AU " + key.toString());
    try {
        bool replaced = library.contains(key);
        const facs::AuEntry* previous = library.find(key);
        library.record(key, muscles, previous ? previous->name : std::string(), previous ? previous->note : std::string());
        library_dirty = true;
        setStatus(std::string(replaced ? "Modified AU " : "Recorded AU ") + key.toString() + " (" +
                  data.catalogue.nameOf(key) + ") from " + std::to_string(muscles.size()) + " muscles");
        reevaluate(false);
        undo_.push_back(std::move(before));
        redo_.clear();
        return true;
    } catch (const std::exception& e) {
        setStatus(e.what(), true);
        return false;
    }
}

bool SuiteState::deleteUnit(const facs::AuKey& key) {
    if (!library.contains(key)) return false;
    checkpoint("delete AU " + key.toString());
    library.remove(key);
    library_dirty = true;
    setStatus("Deleted AU " + key.toString());
    reevaluate(false);
    return true;
}

void SuiteState::previewUnit(const facs::AuKey& key, float intensity) {
    const facs::AuEntry* entry = library.find(key);
    if (!entry) return;
    checkpoint("show AU " + key.toString());
    std::vector<float> values(activations.size(), 0.0f);
    for (const auto& [name, value] : entry->muscles) {
        if (auto index = model.rig.channelIndex(name)) values[*index] = value * intensity;
    }
    setActivations(values);
}

void SuiteState::compose(facs::Expression expression, bool live, bool undoable) {
    if (undoable) checkpoint("compose " + facs::formatFacs(expression));
    composed = std::move(expression);
    reevaluate(live);
}

void SuiteState::reevaluate(bool live) {
    evaluation = facs::evaluate(composed, library, use_rules ? &data.rules : nullptr, mixer);
    if (live) setActivations(facs::toRigOrder(evaluation->muscles, model.rig));
}

}  // namespace facsimile::ui

namespace facsimile::ui {

SuiteState::Snapshot SuiteState::snapshot(std::string what) const {
    return Snapshot{std::move(what), activations, library, library_dirty, composed};
}

void SuiteState::restore(const Snapshot& s) {
    activations = s.activations;
    library = s.library;
    library_dirty = s.library_dirty;
    composed = s.composed;
    ++pose_version;
    evaluation = facs::evaluate(composed, library, use_rules ? &data.rules : nullptr, mixer);
}

void SuiteState::checkpoint(std::string what) {
    undo_.push_back(snapshot(std::move(what)));
    if (undo_.size() > kUndoDepth) undo_.erase(undo_.begin());
    redo_.clear();
}

bool SuiteState::undo() {
    if (undo_.empty()) return false;
    Snapshot target = std::move(undo_.back());
    undo_.pop_back();
    redo_.push_back(snapshot(target.what));
    restore(target);
    setStatus("Undid " + target.what);
    return true;
}

bool SuiteState::redo() {
    if (redo_.empty()) return false;
    Snapshot target = std::move(redo_.back());
    redo_.pop_back();
    undo_.push_back(snapshot(target.what));
    restore(target);
    setStatus("Redid " + target.what);
    return true;
}

const std::string& SuiteState::undoLabel() const {
    static const std::string none;
    return undo_.empty() ? none : undo_.back().what;
}

const std::string& SuiteState::redoLabel() const {
    static const std::string none;
    return redo_.empty() ? none : redo_.back().what;
}

}  // namespace facsimile::ui
