#pragma once
// What a player session publishes for its readers (the panels, `play`, tests): connection state,
// counters, the Table 5 rows, buffer fills, flow events and the log. The key-frame source writes
// it from its own thread and the playback controller from the main thread; readers copy it.
//
// Times in the journal are seconds on its own steady clock since the session was made, so they
// keep running while playback is paused (the network goes on) and no thread ever reads another
// thread's clock. Append-only streams (log, fill samples, flow events) carry sequence numbers, so
// a reader that keeps its copy (Player::refresh) copies only what is new.

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "stream/statistics.hpp"

namespace facsimile::stream {

enum class ConnectionState {
    Idle,        ///< before start()
    Connecting,  ///< resolving and connecting
    Streaming,   ///< connected, before {-2}
    Ended,       ///< {-2} received: the stream is complete
    Stopped,     ///< stop() ended it
    Failed,      ///< could not connect, or the connection died before {-2}; see last_error
};
std::string_view connectionStateName(ConnectionState state);
bool isTerminal(ConnectionState state);

enum class LogDirection { Received, Sent, Local };
enum class LogKind { Data, Control, Error, Info };

struct LogEntry {
    double seconds{0.0};  ///< session time (see above)
    LogDirection direction{LogDirection::Local};
    LogKind kind{LogKind::Info};
    std::string text;  ///< the packet as on the wire, or a sentence
};

/// A pause or resume the reader sent: marks for the buffer plot.
struct FlowEvent {
    double seconds{0.0};
    bool pause{true};  ///< false: resume
    std::size_t receiver_fill{0};
};

/// Buffer fill after a change; consecutive changes within 5 ms share one sample.
struct FillSample {
    double seconds{0.0};
    std::size_t receiver_fill{0};
    std::size_t playout_fill{0};
};

/// Everything the network console and the buffer visualiser show.
struct PlayerSnapshot {
    std::uint64_t version{0};  ///< grows with every change
    double seconds{0.0};       ///< session time now

    ConnectionState connection{ConnectionState::Idle};
    std::string server;      ///< "host:port"
    std::string last_error;  ///< empty unless Failed (or a stop after a failure)
    int session{1};          ///< 1, then 2, 3, ... for each Player::reconnect()
    /// Steady-clock seconds since the server was last heard from: its last byte, the connection,
    /// or the player's last {-3}. 0 before connecting. The silence timeout fails the session when
    /// this reaches silence_timeout_seconds while the player waits for the stream.
    double seconds_since_heard{0.0};
    double silence_timeout_seconds{0.0};  ///< the setting; 0 never times out
    /// The mode the server accepted after the player's hello ("full", "changes", "keyframes");
    /// empty when no extension was offered or no answer came.
    std::string stream_mode;

    std::size_t receiver_fill{0};
    std::size_t receiver_capacity{0};
    std::size_t playout_fill{0};
    std::size_t playout_capacity{0};
    int threshold_percent{0};
    std::size_t resume_fill{0};          ///< the threshold line, in packets
    bool paused_by_flow_control{false};  ///< {-1} sent and no {-3} since
    int player_buffer_state{0};          ///< 0 when Playout is empty, 1 otherwise
    int current_frame_state{0};          ///< 1 while interpolating between key frames
    double interpolation_progress{0.0};  ///< 0..1 through the current transition
    std::string current_key_frame;       ///< canonical packet of the key frame played towards
    std::string current_refined;         ///< its AUs after the blender, FACS notation
    bool finished{false};                ///< see Player::finished()

    SessionCounters counters;
    std::vector<ExpressionStats> expressions;  ///< Table 5, in order of first arrival
    std::deque<FlowEvent> flow_events;         ///< the last kHistorySeconds
    std::deque<FillSample> fill_history;       ///< the last kHistorySeconds
    std::deque<LogEntry> log;                  ///< the most recent kLogCapacity entries
    std::uint64_t log_dropped{0};              ///< older entries no longer kept

    // Where each append-only stream's copy starts and ends, by sequence number: what a refresh
    // has already copied. The first entry of `log` is number log_dropped.
    std::uint64_t fill_first{0};
    std::uint64_t flow_first{0};
    std::uint64_t stats_version{0};  ///< the `expressions` copied
    std::uint64_t journal{0};        ///< which session's journal this is a copy of
};

/// The published state of one session, thread-safe. Writers change it under its lock with
/// change(); readers copy it with copyInto().
class SessionJournal {
  public:
    static constexpr std::size_t kLogCapacity = 1000;
    static constexpr double kHistorySeconds = 60.0;
    /// Fill changes closer together than this share one history sample.
    static constexpr double kFillSampleSeconds = 0.005;
    static constexpr std::size_t kMaxFillSamples = 12000;
    static constexpr std::size_t kMaxFlowEvents = 1000;

    /// The state behind the lock. Only change() and copyInto() reach it.
    struct State {
        ConnectionState connection{ConnectionState::Idle};
        std::string last_error;
        std::string stream_mode;
        std::chrono::steady_clock::time_point last_heard{};  ///< {} before connecting
        std::size_t receiver_fill{0};
        bool paused_by_flow_control{false};
        SessionCounters counters;
        StatisticsTable stats;
        // Published by the playback controller.
        int current_frame_state{0};
        double progress{0.0};
        std::string key_frame;
        std::string refined;

        void log(LogDirection direction, LogKind kind, std::string text);
        /// A sample of both fills now (Playout's from the caller).
        void recordFill(std::size_t playout_fill);
        void recordFlow(bool pause);
        /// The Table 5 rows changed.
        void statsChanged() { ++stats_version_; }
        double now() const;

      private:
        friend class SessionJournal;
        std::chrono::steady_clock::time_point epoch_{};
        std::deque<LogEntry> log_;
        std::uint64_t log_first_{0};
        std::deque<FillSample> fills_;
        std::uint64_t fill_first_{0};
        std::deque<FlowEvent> flows_;
        std::uint64_t flow_first_{0};
        std::uint64_t stats_version_{0};
    };

    SessionJournal();

    /// Runs `fn(State&)` under the lock, then marks a change and wakes waitForChange().
    template <class Fn>
    decltype(auto) change(Fn&& fn) {
        std::lock_guard lock(mutex_);
        struct Touch {
            SessionJournal& journal;
            ~Touch() {
                ++journal.version_;
                journal.changed_.notify_all();
            }
        } touch{*this};
        return fn(state_);
    }
    /// Runs `fn(State&)` under the lock; marks a change only when it returns true (for writers
    /// that update a value readers need not be woken for, such as interpolation progress).
    template <class Fn>
    void changeIf(Fn&& fn) {
        std::lock_guard lock(mutex_);
        if (fn(state_)) {
            ++version_;
            changed_.notify_all();
        }
    }
    /// Runs `fn(const State&)` under the lock, changing nothing.
    template <class Fn>
    decltype(auto) read(Fn&& fn) const {
        std::lock_guard lock(mutex_);
        return fn(static_cast<const State&>(state_));
    }

    /// Brings `into` up to date: nothing when its version is current; otherwise the scalar state,
    /// the Table 5 rows if they changed, and only the log lines, fill samples and flow events
    /// that `into` lacks (the last fill sample again, since a sample absorbs changes for 5 ms).
    /// `fill_in(State&, PlayerSnapshot&)` adds what the journal does not hold, under the lock.
    template <class Fill>
    void copyInto(PlayerSnapshot& into, Fill&& fill_in) const {
        std::lock_guard lock(mutex_);
        if (into.journal != id_) {
            into = PlayerSnapshot{};
            into.journal = id_;
        }
        into.seconds = state_.now();
        into.seconds_since_heard = secondsSinceHeardLocked();
        if (into.version == version_ && version_ != 0) return;
        copyLocked(into);
        fill_in(static_cast<const State&>(state_), into);
    }

    std::uint64_t version() const;
    std::uint64_t waitForChange(std::uint64_t seen_version,
                                std::chrono::milliseconds timeout) const;

  private:
    void copyLocked(PlayerSnapshot& into) const;
    double secondsSinceHeardLocked() const;

    mutable std::mutex mutex_;
    mutable std::condition_variable changed_;
    const std::uint64_t id_;  ///< unique per journal, from 1
    std::uint64_t version_{0};
    State state_;
};

}  // namespace facsimile::stream
