#pragma once
// The remote player's settings (the paper's Figure 4 fields), their validation as data, and the
// resources a session evaluates packets with.

#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "facs/blender.hpp"
#include "facs/expressions.hpp"
#include "facs/library.hpp"
#include "facs/mixer.hpp"
#include "stream/extension.hpp"
#include "stream/field_problem.hpp"
#include "stream/protocol.hpp"

namespace facsimile::stream {

/// The Figure 4 fields.
struct PlayerSettings {
    /// The key-frame source, by URL scheme (key_frame_source.hpp): "tcp" is the paper's
    /// plain-text protocol over TCP.
    std::string scheme = "tcp";
    std::string host = "127.0.0.1";
    int port = kDefaultPort;
    /// Sources that take a subject (nats): the stream's subject, and the cluster members to try
    /// after host:port, in order.
    std::string subject;
    std::vector<HostPort> more_servers;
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
    /// Acknowledge every `ack_every` data packets, together in one segment (docs/protocol.md
    /// "Headers"); 1 acknowledges each at once, the paper's behaviour. An acknowledgement is held
    /// at most `ack_delay_seconds`, and never past a control code, so a server whose window is
    /// smaller than `ack_every` is slowed, never stalled. 1..kMaxAckEvery.
    int ack_every = 1;
    double ack_delay_seconds = 0.1;  ///< (0, kMaxAckDelaySeconds]

    static constexpr int kMaxBufferSize = 10000;
    static constexpr int kMaxAckEvery = 64;
    static constexpr double kMaxAckDelaySeconds = 1.0;
    static constexpr double kMaxSilenceTimeoutSeconds = 3600.0;

    /// Receiver fill at or below which a paused reader resumes: buffer_size x threshold / 100,
    /// rounded down.
    std::size_t resumeFill() const;
};

/// The fields validation can blame: the PlayerSettings members, and the session's resources.
enum class PlayerField {
    Scheme,
    Host,
    Port,
    Subject,
    BufferSize,
    PlayerBufferSize,
    Speed,
    Threshold,
    Rules,
    Mixer,
    Link,
    Extensions,
    SilenceTimeout,
    AckEvery,
    AckDelay,
    Library,       ///< PlayerResources::library
    Continuation,  ///< SessionContinuation::activations
};

/// The engine's own name of a field, the PlayerSettings member ("buffer_size"): for messages of
/// callers that have no name of their own (SettingsError::what()).
std::string_view playerFieldName(PlayerField field);

/// One invalid field with the reason; see FieldProblem.
using SettingsProblem = FieldProblem<PlayerField>;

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

}  // namespace facsimile::stream
