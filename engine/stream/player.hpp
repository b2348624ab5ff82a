#pragma once
// The remote player (paper section 4.3): plays an AU stream as face animation.
//
//   KeyFrameSource (own thread; "tcp": the paper's AU Reader, tcp_reader.hpp)
//       -> KeyFrameHandoff (the Playout FIFO, Player Buffer Size; bounded, single producer and
//          single consumer)
//       -> Playback Controller (update(), main thread): key frames, interpolated at Player Speed
//   Both sides publish into the SessionJournal, which snapshot() and refresh() copy.
//
// The source is chosen by PlayerSettings::scheme from the registry (key_frame_source.hpp). The
// Playback Controller runs in update(), on the caller's (main) thread: it takes the next key frame
// from the handoff and interpolates linearly from the current muscle values to it over the key
// frame's duration on the Clock, current_frame_state 1 meanwhile; the end frame becomes the next
// start frame. Transitions follow each other back to back, so the rate is constant whatever the
// display's frame rate. Live frames (the live mode) jump at once, and between them update() shows
// what the frame's LivePredictor says for now, evaluated on the owner's thread. Only update()
// touches the controller; the source never touches rendering, and the Clock is read by the
// controller's thread only.
//
// A Player runs one session: start() once, then stop() (or requestStop() and later destruction)
// or the end of the stream; make a new Player to connect again (reconnect() makes one that
// continues the face). snapshot(), finished() and waitForChange() may be called from any thread;
// everything else from the owner's thread, the one that renders.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "stream/clock.hpp"
#include "stream/key_frame_source.hpp"
#include "stream/player_settings.hpp"
#include "stream/session_journal.hpp"
#include "stream/statistics.hpp"
#include "stream/tcp_reader.hpp"

namespace facsimile::stream {

/// What update() produced.
struct PlaybackFrame {
    std::vector<float> activations;  ///< in the order of the library's ChannelSet
    int current_frame_state{0};
    double progress{0.0};
    std::string key_frame;  ///< canonical packet of the key frame played towards; "" before any
    /// Key frames whose end frame this update reached, in order (usually zero or one).
    std::vector<std::string> reached;
};

/// How a session continues an earlier one (Player::reconnect).
struct SessionContinuation {
    int session{2};                  ///< this session's number
    std::vector<float> activations;  ///< the face to start from, in the library's channel order
    std::string reason;              ///< why the earlier session ended, for the log
};

class Player {
  public:
    static constexpr std::size_t kLogCapacity = SessionJournal::kLogCapacity;
    static constexpr double kHistorySeconds = SessionJournal::kHistorySeconds;
    static constexpr auto kConnectTimeout = kTcpConnectTimeout;

    /// Throws SettingsError for invalid settings or resources (an unknown scheme, rules asked for
    /// but not given, a library without channels). `clock` must outlive the Player.
    Player(PlayerSettings settings, PlayerResources resources, const Clock& clock);
    /// A session that continues another: its face starts at `continuation.activations` (as many
    /// as the library has channels, else SettingsError) and its log says it is reconnecting.
    Player(PlayerSettings settings, PlayerResources resources, const Clock& clock,
           SessionContinuation continuation);
    /// Stops the session (sends {-4} if still streaming) and joins the source's thread: quick
    /// once done() is true.
    ~Player();
    Player(const Player&) = delete;
    Player& operator=(const Player&) = delete;

    /// Starts the key-frame source's thread, which connects to settings.host:port. Returns at
    /// once; watch snapshot().connection. Call once.
    void start();
    /// Reconnection on request: a new session, not started, to the same server with the same
    /// settings, resources and clock, whose face starts where this one's is now (frame()) and
    /// whose log says why it reconnects. Typically called once finished() after a failure. This
    /// session is left as it is.
    std::unique_ptr<Player> reconnect() const;
    /// The user's stop, without waiting: the face freezes where it is at once; the source sends
    /// {-4} if still streaming, closes the connection and discards what is buffered, on its own
    /// thread. Idempotent. Destroy the Player once done() to reap it without blocking.
    void requestStop();
    /// requestStop(), then waits for the source's thread (at most ~0.5 s for {-4} to be
    /// written; longer while a host name resolves). Idempotent.
    void stop();
    /// True once the source's thread has ended (or never started): destruction will not block.
    bool done() const;

    /// Advances the Playback Controller to clock.now().
    const PlaybackFrame& update();
    /// The result of the last update().
    const PlaybackFrame& frame() const;
    /// The current activations by channel name.
    std::map<std::string, float> activationsByName() const;
    const facs::ChannelSet& channels() const;
    const PlayerSettings& settings() const;

    /// A full copy of the published state.
    PlayerSnapshot snapshot() const;
    /// Brings `snapshot` (from an earlier snapshot() or refresh() of this Player, or new) up to
    /// date, copying only what changed: nothing at all when its version is current, and only the
    /// new entries of the log, fill history and flow events. For a GUI frame loop.
    void refresh(PlayerSnapshot& snapshot) const;
    /// True once the session is over (ended, stopped or failed) and everything received has been
    /// played: nothing more will change.
    bool finished() const;
    /// Blocks until the snapshot version differs from `seen_version` or `timeout` passes; returns
    /// the version then. For headless loops and tests that wait for the network.
    std::uint64_t waitForChange(std::uint64_t seen_version,
                                std::chrono::milliseconds timeout) const;

    /// Measurement hook: called on the source's thread as each key frame enters Playout, with
    /// the number of its data packet on the connection (1, 2, ...; rejected packets count) and
    /// the steady-clock time. Set it before start(); it must be quick and must not call back into
    /// the Player.
    using PlayoutObserver = stream::PlayoutObserver;
    void setPlayoutObserver(PlayoutObserver observer);

  private:
    class Impl;
    std::unique_ptr<Impl> impl_;
};

/// The statistics file of `facsimile play --stats`: settings, session counters and the Table 5
/// rows, as pretty-printed JSON.
std::string statisticsJson(const PlayerSnapshot& snapshot, const PlayerSettings& settings);

}  // namespace facsimile::stream
