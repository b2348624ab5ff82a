#include "ui/suite_state.hpp"

#include <algorithm>

namespace facsimile::ui {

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
        setStatus("Opened " + path.string() + " (" + std::to_string(library.size()) + " AUs)");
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
        setStatus("Saved " + std::to_string(library.size()) + " AUs to " + path.string());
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
    try {
        bool replaced = library.contains(key);
        const facs::AuEntry* previous = library.find(key);
        library.record(key, muscles, previous ? previous->name : std::string(), previous ? previous->note : std::string());
        library_dirty = true;
        setStatus(std::string(replaced ? "Modified AU " : "Recorded AU ") + key.toString() + " (" +
                  data.catalogue.nameOf(key) + ") from " + std::to_string(muscles.size()) + " muscles");
        reevaluate(false);
        return true;
    } catch (const std::exception& e) {
        setStatus(e.what(), true);
        return false;
    }
}

bool SuiteState::deleteUnit(const facs::AuKey& key) {
    if (!library.remove(key)) return false;
    library_dirty = true;
    setStatus("Deleted AU " + key.toString());
    reevaluate(false);
    return true;
}

void SuiteState::previewUnit(const facs::AuKey& key, float intensity) {
    const facs::AuEntry* entry = library.find(key);
    if (!entry) return;
    std::vector<float> values(activations.size(), 0.0f);
    for (const auto& [name, value] : entry->muscles) {
        if (auto index = model.rig.channelIndex(name)) values[*index] = value * intensity;
    }
    setActivations(values);
}

void SuiteState::compose(facs::Expression expression, bool live) {
    composed = std::move(expression);
    reevaluate(live);
}

void SuiteState::reevaluate(bool live) {
    evaluation = facs::evaluate(composed, library, use_rules ? &data.rules : nullptr, mixer);
    if (live) setActivations(facs::toRigOrder(evaluation->muscles, model.rig));
}

}  // namespace facsimile::ui
