#pragma once
// A live tracker or peer system feeding `serve`: a receiver thread that turns what arrives (UDP
// datagrams, ZeroMQ messages, lines on standard input, rows of a growing CSV) into frames of a
// LiveFeed, which the server streams like any other source.
//
// Threading: start() and stop() from the owner's thread (the command's); the receiver's own
// thread does everything else, including the log calls. Counters are atomics, readable anywhere.

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "stream/live_feed.hpp"

namespace facsimile::stream {

/// What a receiver has seen, for logs and tests (absence is shown by these, never by waiting).
struct TrackerCounters {
    std::atomic<std::uint64_t> received{0};   ///< datagrams, messages or lines taken in
    std::atomic<std::uint64_t> faces{0};      ///< frames pushed to the feed
    std::atomic<std::uint64_t> no_face{0};    ///< "no face in view": the last face is held
    std::atomic<std::uint64_t> malformed{0};  ///< refused input, each logged or counted
};

class TrackerReceiver {
  public:
    virtual ~TrackerReceiver() = default;
    /// Binds or connects on the calling thread (throws SourceError naming the address and the
    /// reason), then receives on its own thread. Called once.
    virtual void start() = 0;
    /// Ends the receiving thread and finishes the feed. Idempotent.
    virtual void stop() = 0;
    virtual std::shared_ptr<LiveFeed> feed() const = 0;
    virtual const TrackerCounters& counters() const = 0;
    /// "Live Link Face on udp 0.0.0.0:11111", for the serving line.
    virtual std::string describe() const = 0;
};

/// Bad input logged per receiver; later problems are only counted, so a flood cannot flood the
/// log.
inline constexpr std::uint64_t kMaxLoggedTrackerProblems = 20;

}  // namespace facsimile::stream
