#pragma once
// From AUs to muscle values (paper section 4.3.4).
//
// Degree of activation: an AU at intensity i contributes i x its recorded activations. A
// unilateral AU (L12, R12) keeps only the channels of its own side ("Left_..." or "Right_..."),
// zeroes the other side's, and halves the unsided channels (Jaw, Orbicularis_Oris, Mentalis...),
// since one side of the face moves them only about half as much.
//
// Mixers combine the contributions of several AUs per channel:
//  - Average: the mean over the AUs in which that channel is non-zero (paper Table 2), so a
//    channel that only one AU uses keeps its full value;
//  - Maximum: the largest value (paper Table 3). For a channel whose range allows negative
//    values the largest magnitude wins, keeping its sign.

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "facs/au_key.hpp"
#include "facs/channel_set.hpp"
#include "facs/notation.hpp"

namespace facsimile::facs {

enum class MixerKind { Average, Maximum };

std::string_view mixerName(MixerKind kind);
/// "average" or "maximum" (also "avg", "max"), any case; nullopt otherwise.
std::optional<MixerKind> parseMixerKind(std::string_view text);

/// The degree of activation above: `recorded` scaled by `intensity`, filtered by `side`.
/// Channels that end up zero are left out.
std::map<std::string, float> scaledActivations(const std::map<std::string, float>& recorded,
                                               float intensity, Side side);

/// What one AU (or combination) puts into the mixer.
struct Contribution {
    std::string label;  ///< column heading: "12", "L12C", "(1+2):0.4"
    AuKey key;
    float intensity{1.0f};
    Side side{Side::Both};
    std::map<std::string, float> muscles;  ///< after scaling; absent channels are 0
};

/// Column heading for a contribution: the token form for one AU, the key in parentheses for a
/// combination ("L(1+2)B").
std::string contributionLabel(const AuKey& key, float intensity, Side side);

/// The paper's mixer table, for the GUI inspector: one row per channel (in ChannelSet order),
/// one column per contribution, and the mixed value of each row.
struct ContributionTable {
    MixerKind mixer{MixerKind::Average};
    std::vector<std::string> channels;       ///< row names
    std::vector<std::string> labels;         ///< column names
    std::vector<std::vector<float>> values;  ///< values[row][column]
    std::vector<int> active;                 ///< per row: how many columns are non-zero
    std::vector<float> mixed;                ///< per row: the mixer's result

    std::optional<std::size_t> row(std::string_view channel) const;
    std::optional<std::size_t> column(std::string_view label) const;
    /// The mixed value of a channel; 0 for a channel not in the table.
    float mixedValue(std::string_view channel) const;
};

/// Mixes contributions over `channels`. Throws std::invalid_argument when a contribution names a
/// channel outside `channels`.
ContributionTable mix(const std::vector<Contribution>& contributions, const ChannelSet& channels,
                      MixerKind kind);

}  // namespace facsimile::facs
