#pragma once
// The remote player (paper section 4.3): plays an AU stream from a server as face animation.
//
//   socket -> AU Reader thread -> Receiver buffer (Buffer Size) -> Playout FIFO (Player Buffer
//   Size)
//          -> Playback Controller (main thread): key frames, interpolated at Player Speed
//
// The AU Reader runs on a thread of its own. It acknowledges every packet with {1}, evaluates it
// (AU Blender with the co-occurrence rules if enabled, then the AU Mixer) into a key frame and
// puts it in the Receiver. When the Receiver is full it sends {-1} (before the acknowledgement, so
// a stop-and-wait server never sends into a full buffer) and stops reading the socket; when the
// Receiver has drained to the Server Buffer Threshold it sends {-3}. Whenever player_buffer_state
// is 0 (Playout empty) it moves up to Player Buffer Size key frames from the Receiver to Playout.
//
// The Playback Controller runs in update(), on the caller's (main) thread: it takes the next key
// frame from Playout and interpolates linearly from the current muscle values to it over Player
// Speed ms of the Clock, current_frame_state 1 meanwhile; the end frame becomes the next start
// frame. Transitions follow each other back to back, so the rate is constant whatever the
// display's frame rate. Only update() touches the controller; the reader never touches rendering.
//
// A Player runs one session: start() once, then stop() or the end of the stream; make a new Player
// to connect again (reconnect() makes one that continues the face). snapshot(), finished() and waitForChange() may be called from any thread;
// update(), frame() and activationsByName() from one thread only (the one that renders).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "facs/blender.hpp"
#include "facs/expressions.hpp"
#include "facs/library.hpp"
#include "facs/mixer.hpp"
#include "stream/clock.hpp"
#include "stream/extension.hpp"
#include "stream/protocol.hpp"
#include "stream/statistics.hpp"

namespace facsimile::stream {

/// The Figure 4 fields.
struct PlayerSettings {
    std::string host = "127.0.0.1";
    int port = kDefaultPort;
    int buffer_size = 100;        ///< Receiver capacity in packets, 1..kMaxBufferSize
    int player_buffer_size = 30;  ///< Playout capacity in packets, 1..buffer_size
    int speed_ms = 250;           ///< Player Speed: ms per paper key-frame transition, 1..1000
                                  ///< (timed frames of an extension carry their own timing)
    int threshold_percent = 40;   ///< Server Buffer Threshold: resume at this Receiver fill, 1..100
    bool use_rules = true;        ///< apply the co-occurrence rules (AU Blender)
    facs::MixerKind mixer = facs::MixerKind::Average;
    /// The link the bandwidth percentage refers to; Table 5's is a 100 Mbps LAN.
    double link_bits_per_second = 100e6;
    /// Protocol extensions to offer the server in a hello (changes, keyframes; docs/protocol.md).
    /// Empty: the paper's protocol only, and the player sends nothing but control codes.
    std::vector<StreamMode> extensions;
    /// While the player waits for the stream (connected, not paused by flow control), this long
    /// without a byte from the server means the connection is dead (a hung server, or a host gone
    /// without a word, which TCP alone may not notice for hours): the session fails and plays what
    /// it has. 0 never. Raise it for a server paced slower than one packet per timeout.
    double silence_timeout_seconds = 10.0;

    static constexpr int kMaxBufferSize = 10000;
    static constexpr double kMaxSilenceTimeoutSeconds = 3600.0;

    /// Receiver fill at or below which a paused reader resumes: buffer_size x threshold / 100,
    /// rounded down.
    std::size_t resumeFill() const;
};

/// One invalid field, by its Figure 4 name ("Buffer Size") with the reason.
struct SettingsProblem {
    std::string field;
    std::string message;
};

/// Every problem with `settings`; empty when they are usable.
std::vector<SettingsProblem> validate(const PlayerSettings& settings);

class SettingsError : public std::invalid_argument {
  public:
    explicit SettingsError(std::vector<SettingsProblem> problems);
    const std::vector<SettingsProblem>& problems() const { return problems_; }

  private:
    std::vector<SettingsProblem> problems_;
};

/// What the player evaluates packets with. Copied into the Player, so later edits by the caller do
/// not reach a running session.
struct PlayerResources {
    facs::AuLibrary library;  ///< its ChannelSet is the order of the activations the player outputs
    std::optional<facs::Blender> rules;        ///< required when PlayerSettings::use_rules
    std::optional<facs::ExpressionSet> names;  ///< optional: names statistics rows ("happiness")
};

enum class ConnectionState {
    Idle,        ///< before start()
    Connecting,  ///< resolving and connecting
    Streaming,   ///< connected, before {-2}
    Ended,       ///< {-2} received: the stream is complete
    Stopped,     ///< stop() ended it
    Failed,      ///< could not connect, or the connection died before {-2}; see last_error
};
std::string_view connectionStateName(ConnectionState state);

enum class LogDirection { Received, Sent, Local };
enum class LogKind { Data, Control, Error, Info };

struct LogEntry {
    double seconds{0.0};  ///< player clock, since the Player was made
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

/// Everything the network console and the buffer visualiser show, copied under one lock.
struct PlayerSnapshot {
    std::uint64_t version{0};  ///< grows with every change
    double seconds{0.0};       ///< player clock now, since the Player was made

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
    std::vector<FlowEvent> flow_events;        ///< the last kHistorySeconds
    std::vector<FillSample> fill_history;      ///< the last kHistorySeconds
    std::vector<LogEntry> log;                 ///< the most recent kLogCapacity entries
    std::uint64_t log_dropped{0};              ///< older entries no longer kept
};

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
    static constexpr std::size_t kLogCapacity = 1000;
    static constexpr double kHistorySeconds = 60.0;
    static constexpr auto kConnectTimeout = std::chrono::seconds(5);

    /// Throws SettingsError for invalid settings or resources (rules asked for but not given, a
    /// library without channels). `clock` must outlive the Player.
    Player(PlayerSettings settings, PlayerResources resources, const Clock& clock);
    /// A session that continues another: its face starts at `continuation.activations` (as many
    /// as the library has channels, else SettingsError) and its log says it is reconnecting.
    Player(PlayerSettings settings, PlayerResources resources, const Clock& clock,
           SessionContinuation continuation);
    /// Stops the session (sends {-4} if still streaming) and joins the reader thread.
    ~Player();
    Player(const Player&) = delete;
    Player& operator=(const Player&) = delete;

    /// Starts the AU Reader thread, which connects to settings.host:port. Returns at once; watch
    /// snapshot().connection. Call once.
    void start();
    /// Reconnection on request: a new session, not started, to the same server with the same
    /// settings, resources and clock, whose face starts where this one's is now (frame()) and
    /// whose log says why it reconnects. Typically called once finished() after a failure. This
    /// session is left as it is. Main thread only.
    std::unique_ptr<Player> reconnect() const;
    /// The user's stop: sends {-4} if still streaming, closes the connection, discards what is
    /// buffered and freezes the face where it is. Idempotent; waits at most ~0.5 s for the send.
    void stop();

    /// Advances the Playback Controller to clock.now(). Main thread only.
    const PlaybackFrame& update();
    /// The result of the last update(). Main thread only.
    const PlaybackFrame& frame() const;
    /// The current activations by channel name. Main thread only.
    std::map<std::string, float> activationsByName() const;
    const facs::ChannelSet& channels() const;
    const PlayerSettings& settings() const;

    PlayerSnapshot snapshot() const;
    /// True once the session is over (ended, stopped or failed) and everything received has been
    /// played: nothing more will change.
    bool finished() const;
    /// Blocks until the snapshot version differs from `seen_version` or `timeout` passes; returns
    /// the version then. For headless loops and tests that wait for the network.
    std::uint64_t waitForChange(std::uint64_t seen_version,
                                std::chrono::milliseconds timeout) const;

    /// Measurement hook: called on the AU Reader thread as each key frame enters Playout, with
    /// the number of its data packet on the connection (1, 2, ...; rejected packets count) and
    /// the steady-clock time. Set it before start(); it must be quick and must not call back into
    /// the Player.
    using PlayoutObserver =
        std::function<void(std::uint64_t packet_number, std::chrono::steady_clock::time_point)>;
    void setPlayoutObserver(PlayoutObserver observer);

  private:
    class Impl;
    std::unique_ptr<Impl> impl_;
};

/// The statistics file of `facsimile play --stats`: settings, session counters and the Table 5
/// rows, as pretty-printed JSON.
std::string statisticsJson(const PlayerSnapshot& snapshot, const PlayerSettings& settings);

}  // namespace facsimile::stream
