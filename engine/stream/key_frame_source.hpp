#pragma once
// The player's seam between where key frames come from and how they are played.
//
//   KeyFrameSource (its own thread)  --KeyFrameHandoff-->  playback controller (main thread)
//          |  writes                                               |  writes
//          +-------------------> SessionJournal <------------------+  (readers copy it)
//
// A KeyFrameSource turns some transport into evaluated key frames and pushes them into the
// bounded single-producer/single-consumer KeyFrameHandoff (the paper's Playout FIFO); the
// playback controller (Player::update) pops them. The paper's TCP reader (tcp_reader.hpp) is one
// source, chosen by the URL scheme "tcp"; another transport (NATS, a face tracker) is one more
// source file and one line in the registry (key_frame_source.cpp).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "facs/notation.hpp"
#include "stream/clock.hpp"
#include "stream/live_prediction.hpp"
#include "stream/player_settings.hpp"
#include "stream/session_journal.hpp"

namespace facsimile::stream {

/// One packet, evaluated: what the playback controller plays towards.
struct KeyFrame {
    std::string canonical;  ///< formatPacket of the received expression
    std::string name;       ///< from PlayerResources::names, or ""
    std::string refined;    ///< blender output, FACS notation
    std::vector<float> muscles;
    std::size_t bytes{0};
    Clock::duration duration{};      ///< the transition into it
    std::uint64_t packet_number{0};  ///< its data packet on the connection, from 1
    /// Live frames: what the player predicts from this frame on, until the next one, and the
    /// frame's source time (the controller maps source time to its clock on arrival).
    std::optional<LivePredictor> live;
    double source_seconds{0.0};
};

/// The bounded handoff from a source's thread (the only producer) to the playback controller
/// (the only consumer). Thread-safe; push() never blocks, it refuses when full.
class KeyFrameHandoff {
  public:
    explicit KeyFrameHandoff(std::size_t capacity) : capacity_(capacity) {}

    std::size_t capacity() const { return capacity_; }
    /// Producer. False (and `frame` untouched) when full.
    bool push(KeyFrame& frame);
    /// Consumer. The oldest key frame, and whether the handoff is empty after it.
    std::optional<KeyFrame> pop(bool& now_empty);
    std::size_t size() const;
    bool empty() const { return size() == 0; }
    /// Drops everything (a stop); returns how many were dropped. Either side.
    std::size_t clear();

  private:
    const std::size_t capacity_;
    mutable std::mutex mutex_;
    std::deque<KeyFrame> frames_;
};

/// Turns AU sets into key frames with the session's library, rules and mixer; names them from the
/// expression set, and reports each uncalibrated AU once. One thread only (the source's).
class KeyFrameEvaluator {
  public:
    KeyFrameEvaluator(const PlayerSettings& settings, const PlayerResources& resources);

    struct Result {
        KeyFrame key;
        /// AUs (with side) the library does not calibrate, not reported before.
        std::vector<std::string> newly_uncalibrated;
    };
    /// Throws std::exception when the AU set cannot be evaluated.
    Result evaluate(std::vector<facs::AuActivation> aus);

  private:
    const PlayerSettings& settings_;
    const PlayerResources& resources_;
    std::map<std::string, std::string> names_by_packet_;
    std::set<std::string> reported_uncalibrated_;
};

/// Called on the source's thread as each key frame enters the handoff, with its packet number
/// and the steady-clock time (Player::setPlayoutObserver).
using PlayoutObserver =
    std::function<void(std::uint64_t packet_number, std::chrono::steady_clock::time_point)>;

/// What a source works with; every reference outlives the source.
struct KeyFrameSourceContext {
    const PlayerSettings& settings;
    const PlayerResources& resources;
    KeyFrameHandoff& handoff;
    SessionJournal& journal;
    const PlayoutObserver& playout_observer;  ///< may be empty; fixed before start()
};

/// A transport that delivers key frames. Runs its own thread between start() and join(); all
/// its calls come from the Player's owner thread except where noted.
class KeyFrameSource {
  public:
    virtual ~KeyFrameSource() = default;
    /// Starts the thread, which connects and then pushes key frames into the handoff, publishing
    /// its state (connection, counters, log) in the journal. Called once.
    virtual void start() = 0;
    /// The user's stop: the source ends its session (telling the server, if it has a way),
    /// drops what it holds and empties the handoff, on its own thread. Returns at once.
    /// Idempotent.
    virtual void requestStop() = 0;
    /// True once the thread has ended (or never started): join() will not block.
    virtual bool done() const = 0;
    /// Waits for the thread to end; requestStop() first unless the session is over.
    virtual void join() = 0;
    /// The controller took the last key frame (player_buffer_state is 0). Any thread.
    virtual void handoffDrained() = 0;
};

using KeyFrameSourceFactory = std::unique_ptr<KeyFrameSource> (*)(const KeyFrameSourceContext&);

// ---- what every source does the same way, on its own thread ------------------------------------

/// Moves up to `most` key frames from the front of `receiver` into `handoff` (while it takes
/// them); returns their packet numbers, for the playout observer.
std::vector<std::uint64_t> moveIntoHandoff(std::deque<KeyFrame>& receiver, KeyFrameHandoff& handoff,
                                           std::size_t most);
/// The session failed (unless it had already ended): Failed with `why`, counted and logged.
void recordFailure(SessionJournal::State& state, const std::string& why);
/// The user's stop: Stopped (unless already over), `discarded` key frames counted, the Receiver
/// empty, flow control off, logged; `playout_fill` for the fill history.
void recordUserStop(SessionJournal::State& state, std::size_t discarded, std::size_t playout_fill);

/// One kind of source in the registry.
struct KeyFrameSourceKind {
    std::string_view scheme;       ///< "tcp"
    std::string_view description;  ///< for --help and messages
    KeyFrameSourceFactory make;
    /// The address names a subject after the servers (SCHEME://HOST:PORT[,HOST:PORT...]/SUBJECT,
    /// nats_stream.hpp) rather than one host and port.
    bool takes_subject = false;
};

/// Every registered source; the first is the default for addresses without a scheme.
std::span<const KeyFrameSourceKind> keyFrameSourceKinds();
/// The source of `scheme`, or null.
const KeyFrameSourceKind* findKeyFrameSource(std::string_view scheme);
/// "tcp" (or "tcp, nats"): for messages.
std::string knownSchemes();

/// Where a player connects: SCHEME://[HOST:]PORT, or [HOST:]PORT for the default scheme; for a
/// source that takes a subject, SCHEME://HOST:PORT[,HOST:PORT...]/SUBJECT.
struct SourceAddress {
    std::string scheme;
    std::string host;
    int port{kDefaultPort};
    std::string subject;                 ///< sources that take one
    std::vector<HostPort> more_servers;  ///< the servers after the first, in order
};
/// Parses "tcp://10.0.0.2:9999", "10.0.0.2:9999" or "9999" (the default scheme, tcp), or
/// "nats://a:4222,b:4222/face.alice". Throws std::invalid_argument naming the text and the
/// problem: an unknown scheme (listing the known ones), what parseHostPort refuses, or for nats
/// what parseNatsAddress refuses.
SourceAddress parseSourceAddress(std::string_view text,
                                 std::string_view default_host = "127.0.0.1");

}  // namespace facsimile::stream
