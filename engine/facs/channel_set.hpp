#pragma once
// The muscle channels an AU library may drive, with their value ranges. This is the FACS layer's
// view of a face::Rig: only names and ranges, so libraries and tests need no rig geometry.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "face/rig.hpp"

namespace facsimile::facs {

struct ChannelRange {
    std::string name;
    float min_value{0};
    float max_value{1};

    bool contains(double value) const { return value >= min_value && value <= max_value; }
    friend bool operator==(const ChannelRange&, const ChannelRange&) = default;
};

/// Which side of the face a channel belongs to, from its name: "Left_..." or "Right_...". "Left"
/// is the subject's own left. Channels with neither prefix (Jaw, Orbicularis_Oris) are unsided.
enum class ChannelSide { Unsided, Left, Right };
ChannelSide channelSide(std::string_view channel_name);

/// An ordered set of uniquely named channels. A value type; cheap enough to copy per library.
class ChannelSet {
  public:
    ChannelSet() = default;
    /// Throws std::invalid_argument for an empty or repeated name, or min_value > max_value.
    explicit ChannelSet(std::vector<ChannelRange> channels);

    const std::vector<ChannelRange>& channels() const { return channels_; }
    std::size_t size() const { return channels_.size(); }
    bool empty() const { return channels_.empty(); }

    /// The channel with this exact name, or nullptr.
    const ChannelRange* find(std::string_view name) const;
    std::optional<std::size_t> indexOf(std::string_view name) const;
    bool contains(std::string_view name) const { return find(name) != nullptr; }

    friend bool operator==(const ChannelSet&, const ChannelSet&) = default;

  private:
    std::vector<ChannelRange> channels_;
};

/// The channel names and ranges of a rig, in rig order. Uses only the rig's inline accessors,
/// so calling it does not require linking the rig loader.
inline ChannelSet fromRig(const face::Rig& rig) {
    std::vector<ChannelRange> ranges;
    ranges.reserve(rig.channels().size());
    for (const face::Channel& channel : rig.channels())
        ranges.push_back({channel.name, channel.min_value, channel.max_value});
    return ChannelSet(std::move(ranges));
}

}  // namespace facsimile::facs
