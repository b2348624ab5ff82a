#include "ui/suite_state.hpp"

#include <algorithm>

namespace facsimile::ui {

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

void SuiteState::resetActivations() {
    std::fill(activations.begin(), activations.end(), 0.0f);
    ++pose_version;
}

void SuiteState::setStatus(std::string message, bool is_error) {
    status = std::move(message);
    status_is_error = is_error;
}

}  // namespace facsimile::ui
