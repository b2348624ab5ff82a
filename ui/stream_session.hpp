#pragma once
// The suite's remote player session: the Figure 4 settings, the player, an optional local demo
// server (the six basic expressions on loopback, so START works on a fresh install), and a clock
// the user can pause (Space) without stopping the network: the reader keeps receiving and flow
// control does the rest. Main thread only; the player's own reader thread never reaches here.
//
// Nothing here waits for a network thread: STOP, START, RECONNECT and quitting ask the player to
// stop and retire it (with its demo server); update() reaps retired players once their threads
// have ended. Only the destructor waits (bounded by the player's stop), after the window closed.

#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "facs/idle_motion.hpp"
#include "stream/clock.hpp"
#include "stream/encoding.hpp"
#include "stream/player.hpp"
#include "stream/server.hpp"
#include "stream/tracker_receiver.hpp"
#include "ui/settings.hpp"

namespace facsimile::ui {

struct SuiteState;

/// Steady time that stands still while paused. Thread-safe, as a Clock must be: the main thread
/// pauses it while any thread may read it.
class PausableClock final : public stream::Clock {
  public:
    time_point now() const override;
    void setPaused(bool paused);
    bool paused() const;

  private:
    mutable std::mutex mutex_;
    bool paused_ = false;
    time_point paused_at_{};
    duration paused_total_{0};
};

/// Each player settings field as the Network panel labels it (the paper's Figure 4 names).
std::string_view figure4Label(stream::PlayerField field);
/// Each demo server setting as the Network panel labels it.
std::string_view serverFieldLabel(stream::ServerField field);

/// The rate of a growing byte count over a sliding window of the last `window` seconds.
class RateWindow {
  public:
    explicit RateWindow(double window_seconds = 5.0) : window_(window_seconds) {}
    /// `total_bytes` so far at steady time `seconds` (non-decreasing). A smaller total than the
    /// last one (a new session) starts again.
    void add(double seconds, std::uint64_t total_bytes);
    /// Bits per second between the oldest and the newest sample in the window; 0 with fewer than
    /// two samples or no time between them.
    double bitsPerSecond() const;
    void clear() { samples_.clear(); }

  private:
    double window_;
    std::deque<std::pair<double, std::uint64_t>> samples_;
};

class StreamSession {
  public:
    StreamSession() = default;
    /// Stops every session and waits for their threads (bounded by the player's stop).
    ~StreamSession();
    StreamSession(const StreamSession&) = delete;
    StreamSession& operator=(const StreamSession&) = delete;

    stream::PlayerSettings settings;
    bool use_demo_server = true;  ///< serve a stream from inside the suite, on loopback
    bool demo_loop = true;
    /// What the demo server sends: a script or an OpenFace CSV; empty for the six basic
    /// expressions of Table 4.
    std::string demo_source;
    /// The mode the player offers in its hello and the demo server grants (docs/protocol.md,
    /// "Extensions"): full is the paper's protocol, with no hello at all. The tolerance and step
    /// are the demo server's encoder settings.
    stream::EncoderSettings encoding;
    /// Idle head sway and blinks on the streamed face (facs/idle_motion.hpp), for sources that
    /// send no pose or blinks. Off by default; may change while a session runs.
    bool idle_motion = false;

    /// The panel's fields from the user's settings, and back. Unknown names keep the defaults.
    void applyPreferences(const NetworkPreferences& preferences);
    NetworkPreferences preferences() const;

    /// Starts the demo server when asked, then the player. Problems (bad settings, a port in
    /// use) are reported in the status bar and returned as false.
    bool start(SuiteState& state);
    /// Asks the session to stop and retires it; returns at once.
    void stop();
    /// After a session that failed (a dead or restarted server, a silence timeout): a new session
    /// to the same server, starting from the face the failed one shows now, its log saying so.
    /// Until then the failed session plays what it received; what it has not played yet when the
    /// user reconnects is dropped.
    bool reconnect(SuiteState& state);
    bool canReconnect() const;
    /// Pauses or resumes playback (not the connection).
    void togglePause();
    bool paused() const { return clock_.paused(); }
    bool active() const { return player_ != nullptr; }
    /// Stopped players (with their demo servers) whose threads have not ended yet.
    std::size_t retiring() const { return retiring_.size(); }

    /// Advances playback and, while a session runs, puts the player's face on the sliders;
    /// reaps retired players whose threads have ended.
    void update(SuiteState& state);
    const stream::PlayerSnapshot& snapshot() const { return snapshot_; }
    /// What the connection has carried from the server over the last 5 s, headers not counted.
    double receivedBitsPerSecond() const { return received_rate_.bitsPerSecond(); }
    /// The snapshot's connection state in words, for the status bar.
    std::string summary() const;
    std::string demoAddress() const;
    /// The demo server's clients, for the panel (empty without a demo server).
    std::vector<stream::ClientStatus> demoClients() const;

  private:
    /// A stopped session on its way out: the player first, then its demo server.
    struct Retired {
        std::unique_ptr<stream::Player> player;
        std::unique_ptr<stream::Server> server;
        std::unique_ptr<stream::TrackerReceiver> receiver;  ///< a live demo source, after it
    };
    void retire(std::unique_ptr<stream::Player> player, std::unique_ptr<stream::Server> server,
                std::unique_ptr<stream::TrackerReceiver> receiver = nullptr);
    void reap();

    PausableClock clock_;
    std::optional<facs::IdleMotion> idle_;
    stream::Clock::time_point started_{};
    std::unique_ptr<stream::Server> demo_;
    std::unique_ptr<stream::TrackerReceiver> demo_receiver_;  ///< feeding demo_ from a tracker
    std::unique_ptr<stream::Player> player_;
    std::vector<Retired> retiring_;
    /// The player's published state, brought up to date each frame with Player::refresh.
    stream::PlayerSnapshot snapshot_;
    RateWindow received_rate_;
};

}  // namespace facsimile::ui
