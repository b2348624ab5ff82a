#include "facs/mixer.hpp"

#include <cmath>
#include <stdexcept>

#include "facs/ascii.hpp"

namespace facsimile::facs {

std::string_view mixerName(MixerKind kind) {
    return kind == MixerKind::Maximum ? "maximum" : "average";
}

std::optional<MixerKind> parseMixerKind(std::string_view text) {
    const std::string name = ascii::lower(text);
    if (name == "average" || name == "avg") return MixerKind::Average;
    if (name == "maximum" || name == "max") return MixerKind::Maximum;
    return std::nullopt;
}

std::map<std::string, float> scaledActivations(const std::map<std::string, float>& recorded,
                                               float intensity, Side side) {
    std::map<std::string, float> result;
    for (const auto& [channel, value] : recorded) {
        float scaled = value * intensity;
        if (side != Side::Both) {
            const ChannelSide channel_side = channelSide(channel);
            if (channel_side == ChannelSide::Unsided)
                scaled *= 0.5f;
            else if ((channel_side == ChannelSide::Left) != (side == Side::Left))
                scaled = 0.0f;
        }
        if (scaled != 0.0f) result.emplace(channel, scaled);
    }
    return result;
}

std::string contributionLabel(const AuKey& key, float intensity, Side side) {
    if (!key.isCombination()) return formatToken({key.au(), intensity, side});
    // Format the suffix through a single-AU token so that letters and numbers read the same way.
    const std::string suffix = formatToken({1, intensity, Side::Both}).substr(1);
    std::string label = side == Side::Left ? "L" : side == Side::Right ? "R" : "";
    return label + "(" + key.toString() + ")" + suffix;
}

std::optional<std::size_t> ContributionTable::row(std::string_view channel) const {
    for (std::size_t i = 0; i < channels.size(); ++i)
        if (channels[i] == channel) return i;
    return std::nullopt;
}

std::optional<std::size_t> ContributionTable::column(std::string_view label) const {
    for (std::size_t i = 0; i < labels.size(); ++i)
        if (labels[i] == label) return i;
    return std::nullopt;
}

float ContributionTable::mixedValue(std::string_view channel) const {
    const auto index = row(channel);
    return index ? mixed[*index] : 0.0f;
}

ContributionTable mix(const std::vector<Contribution>& contributions, const ChannelSet& channels,
                      MixerKind kind) {
    for (const Contribution& contribution : contributions)
        for (const auto& [channel, value] : contribution.muscles)
            if (!channels.contains(channel))
                throw std::invalid_argument("contribution " + contribution.label +
                                            " drives unknown channel " + channel);

    ContributionTable table;
    table.mixer = kind;
    for (const Contribution& contribution : contributions)
        table.labels.push_back(contribution.label);
    for (const ChannelRange& channel : channels.channels()) {
        std::vector<float> row;
        row.reserve(contributions.size());
        int active = 0;
        double sum = 0.0;
        float strongest = 0.0f;
        for (const Contribution& contribution : contributions) {
            const auto it = contribution.muscles.find(channel.name);
            const float value = it == contribution.muscles.end() ? 0.0f : it->second;
            row.push_back(value);
            if (value == 0.0f) continue;
            ++active;
            sum += value;
            if (std::fabs(value) > std::fabs(strongest)) strongest = value;
        }
        float mixed = 0.0f;
        if (active > 0)
            mixed = kind == MixerKind::Average ? static_cast<float>(sum / active) : strongest;
        table.channels.push_back(channel.name);
        table.values.push_back(std::move(row));
        table.active.push_back(active);
        table.mixed.push_back(mixed);
    }
    return table;
}

}  // namespace facsimile::facs
