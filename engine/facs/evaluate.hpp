#pragma once
// The expression pipeline shared by the GUI, the CLI and the remote player:
// AU set -> blender (optional) -> degree of activation -> mixer -> muscle values.

#include <map>
#include <string>
#include <vector>

#include "facs/blender.hpp"
#include "facs/channel_set.hpp"
#include "facs/library.hpp"
#include "facs/mixer.hpp"
#include "facs/notation.hpp"

namespace facsimile::facs {

struct Evaluation {
    BlendResult blend;                ///< input, refined output and rule trace
    ContributionTable contributions;  ///< what each AU put into the mixer
    std::map<std::string, float>
        muscles;  ///< every channel of the library's ChannelSet; 0 if unused
    /// Tokens of refined AUs the library does not calibrate ("19", "L13"); they contribute nothing.
    std::vector<std::string> uncalibrated;
};

/// Evaluates `expression` against `library` (and its ChannelSet). `rules` may be null: then the
/// AU set is only normalised (sorted, duplicates merged) and no combination is used.
Evaluation evaluate(const Expression& expression, const AuLibrary& library, const Blender* rules,
                    MixerKind mixer);

/// Channel values in `channels` order; channels missing from `muscles` are 0, and entries of
/// `muscles` that are not channels are ignored.
std::vector<float> toDense(const std::map<std::string, float>& muscles, const ChannelSet& channels);

/// Channel values in a rig's channel order, ready for deformation.
inline std::vector<float> toRigOrder(const std::map<std::string, float>& muscles,
                                     const face::Rig& rig) {
    return toDense(muscles, fromRig(rig));
}

}  // namespace facsimile::facs
