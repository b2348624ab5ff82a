#pragma once
// Glass-to-glass delay (issue #16): when the played face shows each source frame.
//
// PlayedFace is the player's playback in AU space, driven by the times packets arrived: the
// player's own decoder (StreamDecoder) with its interpolation (TransitionChain) for paper packets
// and the changes and keyframes modes, or its live predictor (LivePredictor) for live frames,
// which are shown on arrival and predicted between packets on a clock that maps source time to
// arrival time by the earliest arrival seen (arrival - source time, smallest so far).
//
// measurePlayback samples that face every millisecond and, for each source frame, finds the first
// moment at or after the frame was due that every channel is within the tolerance of the frame's
// values: the frame's delay. `facsimile encode` feeds it modelled arrivals (each packet arrives
// when the server sends it: at its frame's time, or a frame later for a keyframes key);
// `facsimile bench` feeds it the arrival times measured on a loopback connection.

#include <cstddef>
#include <optional>
#include <vector>

#include "stream/clock.hpp"
#include "stream/encoding.hpp"
#include "stream/interpolation.hpp"
#include "stream/protocol.hpp"

namespace facsimile::stream {

/// The face a player shows, per AU channel. Not thread-safe.
class PlayedFace {
  public:
    /// `paper_duration` is Player Speed, the transition into each paper packet.
    PlayedFace(std::vector<AuChannel> channels, Clock::duration paper_duration);

    /// A server's event (paper packet, accept, timed frame; control codes are ignored) that
    /// arrived at `arrival_seconds` on the player's clock (non-decreasing). Throws DecodeError
    /// for a packet the player would reject.
    void receive(const WireEvent& event, double arrival_seconds);
    /// The values shown at `now_seconds` (at or after every arrival so far).
    const std::vector<float>& at(double now_seconds);

  private:
    struct Waiting {
        Transition transition;
        double arrival{0.0};
    };
    std::vector<AuChannel> channels_;
    StreamDecoder decoder_;
    TransitionChain chain_;
    std::vector<Waiting> waiting_;
    std::size_t next_waiting_{0};
    std::optional<double> live_offset_;  ///< live: arrival - source time, smallest so far
    std::vector<float> values_;
};

/// A server's event and when it arrived, on the player's clock in seconds.
struct Arrival {
    WireEvent event;
    double seconds{0.0};
};

struct Playback {
    Latency latency;
    /// |shown - source| with the face's constant delay taken out: each frame compared at its due
    /// time plus aligned_delay_seconds, the delay (0..the largest measured, in 1 ms steps) at
    /// which the mean error is smallest.
    Fidelity fidelity;
    double aligned_delay_seconds{0.0};
};

/// Plays `arrivals` (in order) through a PlayedFace over `track`'s channels and measures each
/// frame's delay against `tolerance`. Frame i is due at `frame_zero_seconds` + (its time - the
/// first frame's time), on the clock of the arrivals. Throws DecodeError as PlayedFace does.
Playback measurePlayback(const AuTrack& track, const std::vector<Arrival>& arrivals,
                         double frame_zero_seconds, Clock::duration paper_duration,
                         double tolerance);

/// The arrivals of a server's packets sent at `sent_seconds` each, with no network between:
/// `packets` are whole packets as on the wire, one each.
std::vector<Arrival> arrivalsOf(const std::vector<std::string>& packets,
                                const std::vector<double>& sent_seconds);

}  // namespace facsimile::stream
