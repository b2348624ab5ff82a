#pragma once
// The Playback Controller's timing and blending (docs/player.md), with no buffers, threads or
// sockets, so that the player and the encoder's fidelity measurement run the same code.
//
// A chain of transitions: each one goes linearly from the values where the last one ended to a
// key frame's target, over the key frame's duration. Transitions follow each other back to back:
// the next one starts at the time the last one ended, not when advance() happened to notice, so
// the rate is constant whatever the caller's frame rate, and an advance() that comes late
// completes every transition it missed. When no key frame is waiting the values hold, and the next
// transition starts at the time of the advance() that finds one.

#include <cstddef>
#include <functional>
#include <optional>
#include <vector>

#include "stream/clock.hpp"

namespace facsimile::stream {

/// One key frame as the controller plays it.
struct Transition {
    std::vector<float> target;   ///< as many values as the chain's width
    Clock::duration duration{};  ///< 0 jumps to the target at once
};

class TransitionChain {
  public:
    /// The next key frame, or nullopt when none is waiting.
    using NextKeyFrame = std::function<std::optional<Transition>()>;
    /// Called once per transition completed: when it started and when it ended (its start plus
    /// its duration), and the time of the advance() that saw it complete.
    using Reached =
        std::function<void(Clock::time_point start, Clock::time_point end, Clock::time_point now)>;

    /// `width` values, all 0 (the neutral face) until the first key frame.
    explicit TransitionChain(std::size_t width);

    /// Plays up to `now`: completes the running transition if it has ended, starts the next key
    /// frame from `next` (back to back), and so on until one is still running at `now` or no key
    /// frame is waiting. `reached` may be empty.
    void advance(Clock::time_point now, const NextKeyFrame& next, const Reached& reached);
    /// Freezes the values where they are; the running transition is dropped.
    void halt() { interpolating_ = false; }

    const std::vector<float>& values() const { return values_; }
    bool interpolating() const { return interpolating_; }
    /// 0..1 through the running transition; 1 after one completed.
    double progress() const { return progress_; }

  private:
    std::vector<float> values_;
    std::vector<float> from_;
    std::vector<float> to_;
    Clock::time_point start_{};
    Clock::duration duration_{};
    bool interpolating_{false};
    double progress_{0.0};
};

}  // namespace facsimile::stream
