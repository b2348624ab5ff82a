#pragma once
// Where the playback controller takes its time from. Production uses the steady clock; tests and
// frame-exact rendering (`facsimile play --frames`) drive a ManualClock by hand, so playback does
// not depend on how fast the machine is.

#include <atomic>
#include <chrono>

namespace facsimile::stream {

class Clock {
  public:
    using time_point = std::chrono::steady_clock::time_point;
    using duration = std::chrono::steady_clock::duration;

    virtual ~Clock() = default;
    /// Monotonic. May be called from any thread.
    virtual time_point now() const = 0;
};

class SteadyClock final : public Clock {
  public:
    time_point now() const override { return std::chrono::steady_clock::now(); }
};

/// Time stands still until advance() or set(); both are thread-safe.
class ManualClock final : public Clock {
  public:
    time_point now() const override {
        return time_point(duration(ticks_.load(std::memory_order_acquire)));
    }
    void advance(duration step) { ticks_.fetch_add(step.count(), std::memory_order_acq_rel); }
    void set(time_point at) {
        ticks_.store(at.time_since_epoch().count(), std::memory_order_release);
    }

  private:
    std::atomic<duration::rep> ticks_{0};
};

/// Seconds between two time points, as a double.
inline double secondsBetween(Clock::time_point from, Clock::time_point to) {
    return std::chrono::duration<double>(to - from).count();
}

}  // namespace facsimile::stream
