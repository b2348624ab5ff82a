#pragma once
// Liveliness for a face whose source sends no head pose or blinks (a script, a hand-made stream):
// a slow head sway and spontaneous blinks at natural rates, added to the activations a player
// shows. A switch, off by default and off while calibrating: it changes what the face shows.
//
// Rates: adults blink about 15-20 times a minute in conversation, each blink about 0.3 s (closing
// faster than opening); at rest the head sways by a degree or two at well under 1 Hz. The sway
// is a sum of slow sines at unrelated frequencies, so it never visibly repeats; a blink falls at a
// pseudo-random moment in each 3.5 s slot (about 17 a minute). Both are functions of time alone,
// so a frame at a given time always looks the same.
//
// Immutable after construction; apply() may be called from any thread on its own buffer.

#include <cstddef>
#include <cstdint>
#include <span>
#include <utility>
#include <vector>

#include "face/rig.hpp"
#include "facs/library.hpp"

namespace facsimile::facs {

class IdleMotion {
  public:
    static constexpr double kBlinkSlotSeconds = 3.5;
    static constexpr double kBlinkSeconds = 0.3;

    /// Finds the head channels of `rig` and the muscles of the library's AU 45 (none when the
    /// library has no 45: then there are no blinks).
    IdleMotion(const face::Rig& rig, const AuLibrary& library, std::uint32_t seed = 1);

    /// Adds the sway at `seconds` to the head channels when none of them is active (a source
    /// with pose keeps its own), and a blink's closure to the AU 45 muscles (the larger value
    /// wins) unless the face blinks already. `activations` in rig order; values stay in range.
    void apply(double seconds, std::span<float> activations) const;

    /// How shut a blink holds the eyes at `seconds`: 0 open .. 1 closed.
    double blinkClosure(double seconds) const;
    /// The sway at `seconds` in degrees: yaw (to the left), pitch (up), roll (to the left).
    struct Sway {
        double yaw, pitch, roll;
    };
    Sway sway(double seconds) const;

  private:
    struct HeadChannel {
        std::size_t index;
        face::RigidMotion::Axis axis;
        float amount;
    };
    std::vector<HeadChannel> head_;
    std::vector<std::pair<std::size_t, float>> blink_;  ///< channel, activation at full closure
    std::uint32_t seed_;
};

}  // namespace facsimile::facs
