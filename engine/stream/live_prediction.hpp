#pragma once
// The live mode's predictor (docs/protocol.md "The live mode"): what the player shows between
// live frames, computed the same way by the player (StreamDecoder, Player) and by the encoder's
// model of the player, so that the encoder knows at every frame what the face shows.
//
// Each (AU, side) the stream has carried keeps its last two samples (value, source time). At
// source time s after its last sample the player shows, per AU:
//  - hold: the last sample's value;
//  - linear: the line through the last two samples, extended to s but at most kHorizonSeconds
//    past the last sample (then held), clamped to 0..1.
// Which one is decided on each new sample from the data both sides have: linear when the line
// through the two samples before it would have predicted the new one more closely than holding
// did (so an AU that moves steadily is extrapolated, one that steps or jitters is held).
// A sample of a both-sides AU replaces the history of its L and R units, and the other way round,
// as applyChanges does.

#include <cstddef>
#include <optional>
#include <vector>

#include "facs/notation.hpp"

namespace facsimile::stream {

class LivePredictor {
  public:
    /// How far a line is extended past its last sample before the value holds.
    static constexpr double kHorizonSeconds = 0.2;

    /// A live frame at source time `seconds` (non-decreasing): each unit is a new sample.
    void receive(double seconds, const std::vector<facs::AuActivation>& samples);
    /// The value of (au, side) the player shows at source time `seconds`; 0 for a unit never
    /// received.
    float valueAt(int au, facs::Side side, double seconds) const;
    /// Every unit with a value above 0 at `seconds`, sorted by code, then side.
    std::vector<facs::AuActivation> at(double seconds) const;
    /// True when some unit is extrapolated at `seconds` (its value may still move).
    bool moving(double seconds) const;

  private:
    struct Unit {
        int au{0};
        facs::Side side{facs::Side::Both};
        double last_seconds{0.0};
        float last{0.0f};
        std::optional<double> previous_seconds;
        float previous{0.0f};
        bool linear{false};
        float valueAt(double seconds) const;
        double slope() const;
    };
    const Unit* find(int au, facs::Side side) const;
    std::vector<Unit> units_;  ///< sorted by code, then side
};

}  // namespace facsimile::stream
