#include "facs/channel_set.hpp"

#include <stdexcept>

namespace facsimile::facs {

ChannelSide channelSide(std::string_view channel_name) {
    if (channel_name.starts_with("Left_")) return ChannelSide::Left;
    if (channel_name.starts_with("Right_")) return ChannelSide::Right;
    return ChannelSide::Unsided;
}

ChannelSet::ChannelSet(std::vector<ChannelRange> channels) : channels_(std::move(channels)) {
    for (std::size_t i = 0; i < channels_.size(); ++i) {
        const ChannelRange& channel = channels_[i];
        if (channel.name.empty())
            throw std::invalid_argument("channel " + std::to_string(i) + " has no name");
        if (!(channel.min_value <= channel.max_value))
            throw std::invalid_argument("channel " + channel.name + " has min_value > max_value");
        for (std::size_t j = 0; j < i; ++j)
            if (channels_[j].name == channel.name)
                throw std::invalid_argument("channel " + channel.name + " appears twice");
    }
}

const ChannelRange* ChannelSet::find(std::string_view name) const {
    for (const ChannelRange& channel : channels_)
        if (channel.name == name) return &channel;
    return nullptr;
}

std::optional<std::size_t> ChannelSet::indexOf(std::string_view name) const {
    for (std::size_t i = 0; i < channels_.size(); ++i)
        if (channels_[i].name == name) return i;
    return std::nullopt;
}

}  // namespace facsimile::facs
