#pragma once
// How an AU stream is put on the wire, and how faithfully the player gets it back
// (docs/protocol.md "Extensions", docs/benchmarks.md "Bandwidth").
//
// Three modes, all plain text:
//  - full: the paper's packets, every frame with every AU it has (what `serve` sends by default);
//  - changes: a timed frame (extension.hpp) whenever an AU's quantised intensity changes, with
//    only the AUs that changed. Quantisation: the intensity rounded to the nearest multiple of
//    `step_hundredths`/100. A frame where nothing changed is not sent; when one is skipped, the
//    next change is preceded by a frame at the skipped frame's time with no AUs, so that the
//    player's interpolation holds the values rather than ramping across the gap;
//  - keyframes: a timed frame only when the player's interpolation from the last key frame would
//    miss the source by more than `tolerance` on some AU at some frame, or `max_interval` has
//    passed. Each key frame lists the AUs whose interpolation needs a new end value (quantised);
//    an AU the player can hold within the tolerance is left out.
//  - live: causal, for calls. At each frame the encoder asks what the player would show from the
//    live frames it already has (LivePredictor: hold, or a line through an AU's last two samples
//    where that erred less) and sends a timed frame at once when some AU would miss by more than
//    `tolerance`, with every AU that misses by more than half of it (quantised). The player shows
//    each frame on arrival and predicts between them, so the face is behind the source by the
//    network alone. At most `max_interval` passes without a packet (an empty one if need be).
//
// The encoders are live: they see one frame at a time, as the server paces them, and keep a model
// of what the player holds that is built by applying their own packets with the player's rule
// (applyChanges; the live encoder: the player's own LivePredictor). The keyframes encoder decides
// a key frame when the next frame does not fit, so its packets leave one frame after their time;
// the others send a frame's packet as they are given the frame.

#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "facs/notation.hpp"
#include "stream/clock.hpp"
#include "stream/extension.hpp"
#include "stream/field_problem.hpp"
#include "stream/live_prediction.hpp"
#include "stream/source.hpp"

namespace facsimile::stream {

/// One AU on one side: a column of an AuTrack.
struct AuChannel {
    int au{0};
    facs::Side side{facs::Side::Both};
    friend bool operator==(const AuChannel&, const AuChannel&) = default;
};

/// A stream's AU intensities frame by frame, on the fixed set of channels it uses.
struct AuTrack {
    std::vector<AuChannel> channels;         ///< every (AU, side) the stream uses, ascending
    std::vector<double> seconds;             ///< time of each frame, non-decreasing
    std::vector<std::vector<float>> values;  ///< [frame][channel], 0..1; absent AUs are 0

    std::size_t frameCount() const { return seconds.size(); }
    /// Mean time between frames; 0 for a single frame.
    double frameInterval() const;
    /// The time the stream covers: frames x frameInterval() (each frame lasts one interval).
    double durationSeconds() const;
    /// The channel vector of an AU set; AUs on channels the track lacks are ignored.
    std::vector<float> valuesOf(const std::vector<facs::AuActivation>& aus) const;
};

/// The values of `aus` on `channels` (in their order; 0 where absent; AUs on other channels
/// ignored).
std::vector<float> channelValues(const std::vector<AuChannel>& channels,
                                 const std::vector<facs::AuActivation>& aus);

/// Time of each frame of `source`: `rate_hz` when given (frame i at i / rate), else a timed
/// source's timestamps. Throws SourceError for an untimed source without a rate.
std::vector<double> frameTimes(const StreamSource& source, std::optional<double> rate_hz);

/// The AU track of `source`'s packets, frame i at `seconds[i]`. Throws SourceError naming the
/// frame's line for a packet that is not an AU set, or when the sizes differ.
AuTrack trackOf(const StreamSource& source, std::vector<double> seconds);

struct EncoderSettings {
    StreamMode mode = StreamMode::Full;
    double tolerance = 0.1;     ///< keyframes, live: largest miss allowed, intensity units (0..1]
    int step_hundredths = 2;    ///< changes, keyframes: quantisation step, 1..100 hundredths
    double max_interval = 0.5;  ///< keyframes: seconds between key frames at most, (0, 60];
                                ///< live: seconds between packets at most

    static constexpr double kMaxIntervalSeconds = 60.0;
};

/// The fields of ServerSettings and EncoderSettings that validation can blame (the encoder's are
/// also `facsimile encode`'s).
enum class ServerField {
    Host,
    Port,
    Window,
    Rate,
    MaxClients,
    Threads,
    AckTimeout,
    Coalesce,
    Mode,
    Tolerance,
    Step,
    MaxInterval,
};
/// The engine's own name of a field, the settings member in words ("max clients"): for messages
/// of callers without names of their own (ServerError::what(), std::invalid_argument).
std::string_view serverFieldName(ServerField field);
using ServerProblem = FieldProblem<ServerField>;
/// "NAME MESSAGE; NAME MESSAGE", in the engine's own names.
std::string describeProblems(const std::vector<ServerProblem>& problems);

/// Problems with `settings`; empty when usable.
std::vector<ServerProblem> validate(const EncoderSettings& settings);

/// Applies a timed frame's AUs to the AU set a player holds, the player's rule: each AU replaces
/// every unit of the same code on an overlapping side (a both-sides AU overlaps L and R), and an
/// intensity of 0 only removes. The result is sorted by code, then side.
void applyChanges(std::vector<facs::AuActivation>& state,
                  const std::vector<facs::AuActivation>& changes);

/// The live encoder of one connection in the changes, keyframes or live mode. Not thread-safe.
class StreamEncoder {
  public:
    virtual ~StreamEncoder() = default;
    /// Starts from what the player already holds: an AU set at source time `base_seconds`
    /// (nullopt: nothing yet, the neutral face). Call once, before push().
    virtual void start(const std::vector<facs::AuActivation>& player_holds,
                       std::optional<double> base_seconds) = 0;
    /// The next frame (times non-decreasing; `values` in the order of the encoder's channels):
    /// appends the packets to send now to `out`.
    virtual void push(double seconds, std::span<const float> values,
                      std::vector<std::string>& out) = 0;
    /// The next frame as an AU set, as frames arrive from a live source: an (AU, side) the
    /// encoder has not seen becomes a new channel, at 0 in every earlier frame. The packets are
    /// the same as if the channel had been known from the start.
    virtual void push(double seconds, const std::vector<facs::AuActivation>& aus,
                      std::vector<std::string>& out) = 0;
    /// The source has ended: appends what is still owed (the keyframes encoder's last key).
    virtual void finish(std::vector<std::string>& out) = 0;
};

/// An encoder for `settings.mode` (changes, keyframes or live) over `channels` (more are added as
/// AU-set frames bring them). Throws std::invalid_argument for Full (paper packets need no
/// encoder) or invalid settings.
std::unique_ptr<StreamEncoder> makeEncoder(const EncoderSettings& settings,
                                           std::vector<AuChannel> channels = {});

/// A decoding problem in a stream: a timed frame before an accept, a time going backwards.
class DecodeError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

/// The player's side: turns paper packets and extension packets into key frames. Holds the AU set
/// the player has, which timed frames change. Not thread-safe.
class StreamDecoder {
  public:
    struct KeyFrame {
        std::vector<facs::AuActivation> aus;  ///< the whole AU set to play towards
        Clock::duration duration{};           ///< the transition into it
        std::optional<double> seconds;        ///< timed frames: their source time
    };

    /// `paper_duration` is Player Speed: the transition into each paper packet.
    explicit StreamDecoder(Clock::duration paper_duration) : paper_duration_(paper_duration) {}

    /// A paper packet: its AU set replaces what the player holds.
    KeyFrame paper(const facs::Expression& packet);
    /// {=mode@base}: from now on timed frames are expected (unless the mode is full). Throws
    /// DecodeError for a second accept.
    void accept(const ExtensionPacket& packet);
    /// A timed frame: its AUs change the set; the transition lasts from the previous timed frame's
    /// time (or the accept's base) to its own, 0 for the first without a base. Live: its AUs are
    /// new samples for predictor(), the set is what it predicts at the frame's time, and the
    /// transition is 0 (shown on arrival). Throws DecodeError before an accept of an extension,
    /// or when its time is before the previous one; the set is then unchanged.
    KeyFrame timed(const ExtensionPacket& packet);

    /// The mode the server accepted; nullopt before an accept.
    std::optional<StreamMode> mode() const { return mode_; }
    const std::vector<facs::AuActivation>& holds() const { return state_; }
    /// Live: what the player shows between live frames (empty before the first).
    const LivePredictor& predictor() const { return predictor_; }

  private:
    LivePredictor predictor_;
    Clock::duration paper_duration_;
    std::optional<StreamMode> mode_;
    std::optional<double> last_seconds_;
    std::vector<facs::AuActivation> state_;
};

/// How close the player comes to the source: |played - source| per AU channel and frame.
struct Fidelity {
    double mean_abs_error{0.0};
    double max_abs_error{0.0};
    double p95_abs_error{0.0};
    std::size_t samples{0};  ///< frames x channels
};

/// The Fidelity of |played - source| values (frames x channels).
Fidelity summariseErrors(std::vector<double> errors);

/// Source frames' delays to the face, in seconds.
struct Latency {
    double p50_seconds{0.0};
    double p95_seconds{0.0};
    double max_seconds{0.0};
    std::size_t frames{0};  ///< frames the face came within the tolerance of
    std::size_t unreached{
        0};  ///< frames it did not, within kSearchSeconds of being due (playback_model.hpp)
    static constexpr double kSearchSeconds = 2.0;
};

/// Plays `server_bytes` (everything a server sent, as on the wire) through the player's own
/// decoder and interpolation (StreamDecoder, TransitionChain) with every packet already there,
/// and compares it with `track` at each source frame's time. Paper packets stand for one frame
/// each, in order, and play over `paper_duration`; the comparison is aligned on the moment the
/// first key frame is reached. Throws DecodeError for a stream the player would reject.
Fidelity measureFidelity(const AuTrack& track, std::string_view server_bytes,
                         Clock::duration paper_duration);

/// What one encoding of a source costs and how faithful it is (`facsimile encode`).
struct EncodingReport {
    EncoderSettings settings;
    std::size_t frames{0};
    std::size_t channels{0};
    double duration_seconds{0.0};
    std::size_t data_packets{0};  ///< AU packets (paper or timed)
    std::size_t data_bytes{0};
    std::size_t control_packets{0};  ///< the accept (extensions) and {-2}
    std::size_t control_bytes{0};
    std::size_t upstream_packets{0};  ///< the hello (extensions) and one {1} per data packet
    std::size_t upstream_bytes{0};
    double max_key_interval_seconds{0.0};  ///< longest gap between data packets' times
    Fidelity fidelity;
    /// Modelled glass to glass (measurePlayback): each packet arrives as the server sends it,
    /// a frame's delay measured against `settings.tolerance` in every mode.
    Latency latency;
    std::string server_bytes;  ///< the whole stream as sent

    std::size_t packets() const { return data_packets + control_packets; }
    std::size_t bytes() const { return data_bytes + control_bytes; }
    double bitsPerSecond() const;
    /// Bit rate with `overhead_bytes` of headers on every packet (TCP_NODELAY: one segment each).
    double bitsPerSecondWithOverhead(double overhead_bytes) const;
};

/// Encodes `track` (of `source`) as a server in `settings.mode` would for a player that asked for
/// it from the start, and measures it. Full uses `source`'s own packets, played at a Player Speed
/// of the track's frame interval (the speed at which the paper's player keeps the source's pace).
/// Throws std::invalid_argument for invalid settings or a track of another source.
EncodingReport encodeStream(const StreamSource& source, const AuTrack& track,
                            const EncoderSettings& settings);

}  // namespace facsimile::stream
