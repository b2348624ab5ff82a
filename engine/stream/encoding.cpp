#include "stream/encoding.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "stream/interpolation.hpp"
#include "stream/live_prediction.hpp"
#include "stream/number_format.hpp"
#include "stream/playback_model.hpp"
#include "stream/protocol.hpp"

namespace facsimile::stream {
namespace {

/// Two intensities closer than this are the same value (they are hundredths in floats).
constexpr float kSameIntensity = 1e-6f;

bool overlaps(facs::Side a, facs::Side b) {
    return a == b || a == facs::Side::Both || b == facs::Side::Both;
}

bool channelLess(const AuChannel& a, const AuChannel& b) {
    return a.au != b.au ? a.au < b.au : static_cast<int>(a.side) < static_cast<int>(b.side);
}

Clock::duration toDuration(double seconds) {
    return std::chrono::round<Clock::duration>(std::chrono::duration<double>(seconds));
}

/// The state both encoders share: the channels, the settings, and a model of the AU set the
/// player holds, kept by applying every packet sent with the player's own rule.
class EncoderBase : public StreamEncoder {
  public:
    EncoderBase(const EncoderSettings& settings, std::vector<AuChannel> channels)
        : settings_(settings), channels_(std::move(channels)), player_(channels_.size(), 0.0f) {}

    void start(const std::vector<facs::AuActivation>& player_holds,
               std::optional<double> base_seconds) override {
        holds_.clear();
        applyChanges(holds_, player_holds);
        for (const facs::AuActivation& unit : holds_) channelOf(unit);
        refreshPlayer();
        base_seconds_ = base_seconds;
    }

    using StreamEncoder::push;
    void push(double seconds, const std::vector<facs::AuActivation>& aus,
              std::vector<std::string>& out) final {
        for (const facs::AuActivation& unit : aus) channelOf(unit);
        std::vector<float> values(channels_.size(), 0.0f);
        for (const facs::AuActivation& unit : aus) values[channelOf(unit)] = unit.intensity;
        push(seconds, std::span<const float>(values), out);
    }

  protected:
    /// A channel was inserted at `index`: per-channel state of the encoder shifts up from there.
    virtual void channelInserted(std::size_t index) = 0;
    /// The intensity the wire carries for `value`: the nearest multiple of the step, in
    /// hundredths.
    int quantise(float value) const {
        const double steps =
            std::clamp(static_cast<double>(value), 0.0, 1.0) * 100.0 / settings_.step_hundredths;
        return std::clamp(static_cast<int>(std::lround(steps)) * settings_.step_hundredths, 0, 100);
    }

    /// The AU set the player holds, as applyChanges leaves it.
    const std::vector<facs::AuActivation>& holds() const { return holds_; }

    bool playerHas(std::size_t channel, int hundredths) const {
        return std::abs(player_[channel] - static_cast<float>(hundredths) / 100.0f) <=
               kSameIntensity;
    }

    /// Sends `changes` (channel index, hundredths) at `seconds`, and updates the model.
    void send(double seconds, const std::vector<std::pair<std::size_t, int>>& changes,
              std::vector<std::string>& out) {
        const std::vector<facs::AuActivation> tokens = deltaTokens(changes);
        out.push_back(timedPacket(seconds, tokens));
        std::vector<facs::AuActivation> as_sent;
        for (const facs::AuActivation& unit : tokens)
            as_sent.push_back(
                {unit.au, static_cast<float>(toHundredths(unit.intensity)) / 100.0f, unit.side});
        applyChanges(holds_, as_sent);
        refreshPlayer();
        sent_any_ = true;
    }

    const EncoderSettings settings_;
    std::vector<AuChannel> channels_;  ///< ascending; grows as AU-set frames bring new ones
    std::vector<float> player_;        ///< what the player holds, per channel
    std::optional<double> base_seconds_;
    bool sent_any_ = false;

  private:
    /// The index of `unit`'s channel, inserted in order (at 0 in the past) if it is new.
    std::size_t channelOf(const facs::AuActivation& unit) {
        const AuChannel channel{unit.au, unit.side};
        const auto at = std::lower_bound(channels_.begin(), channels_.end(), channel, channelLess);
        const auto index = static_cast<std::size_t>(at - channels_.begin());
        if (at != channels_.end() && *at == channel) return index;
        channels_.insert(at, channel);
        player_.insert(player_.begin() + static_cast<std::ptrdiff_t>(index), 0.0f);
        refreshPlayer();
        channelInserted(index);
        return index;
    }

    /// The AUs of a timed frame for `changes`. A frame names each AU at most once per side, and
    /// never both sides and one side of the same AU (the notation forbids it); when the changes
    /// of one AU would, the frame writes that AU's whole new state instead: both sides if they
    /// are on, else the single sides that are on, else the AU off.
    std::vector<facs::AuActivation> deltaTokens(
        const std::vector<std::pair<std::size_t, int>>& changes) const {
        std::vector<facs::AuActivation> tokens;
        for (std::size_t i = 0; i < changes.size();) {
            const int au = channels_[changes[i].first].au;
            std::size_t end = i;
            bool both = false;
            bool single = false;
            while (end < changes.size() && channels_[changes[end].first].au == au) {
                (channels_[changes[end].first].side == facs::Side::Both ? both : single) = true;
                ++end;
            }
            if (both && single) {
                auto after = [&](facs::Side side) {
                    for (std::size_t k = i; k < end; ++k)
                        if (channels_[changes[k].first].side == side) return changes[k].second;
                    for (std::size_t c = 0; c < channels_.size(); ++c)
                        if (channels_[c].au == au && channels_[c].side == side)
                            return toHundredths(player_[c]);
                    return 0;
                };
                if (const int value = after(facs::Side::Both); value > 0) {
                    tokens.push_back({au, static_cast<float>(value) / 100.0f, facs::Side::Both});
                } else {
                    const std::size_t before = tokens.size();
                    for (facs::Side side : {facs::Side::Left, facs::Side::Right})
                        if (const int v = after(side); v > 0)
                            tokens.push_back({au, static_cast<float>(v) / 100.0f, side});
                    if (tokens.size() == before) tokens.push_back({au, 0.0f, facs::Side::Both});
                }
            } else {
                for (std::size_t k = i; k < end; ++k)
                    tokens.push_back({au, static_cast<float>(changes[k].second) / 100.0f,
                                      channels_[changes[k].first].side});
            }
            i = end;
        }
        return tokens;
    }

    void refreshPlayer() {
        std::fill(player_.begin(), player_.end(), 0.0f);
        for (const facs::AuActivation& unit : holds_)
            for (std::size_t c = 0; c < channels_.size(); ++c)
                if (channels_[c].au == unit.au && channels_[c].side == unit.side)
                    player_[c] = unit.intensity;
    }

    std::vector<facs::AuActivation> holds_;
};

class ChangesEncoder final : public EncoderBase {
  public:
    using EncoderBase::EncoderBase;
    using EncoderBase::push;

    void push(double seconds, std::span<const float> values,
              std::vector<std::string>& out) override {
        std::vector<std::pair<std::size_t, int>> changes;
        for (std::size_t c = 0; c < channels_.size(); ++c)
            if (const int q = quantise(values[c]); !playerHas(c, q)) changes.emplace_back(c, q);
        if (changes.empty()) {
            skipped_seconds_ = seconds;
            return;
        }
        // Hold until the last unchanged frame, so the change does not ramp across the gap. Before
        // anything is on the player (and with no base) there is nothing to hold.
        if (skipped_seconds_ && (sent_any_ || base_seconds_)) send(*skipped_seconds_, {}, out);
        skipped_seconds_.reset();
        send(seconds, changes, out);
    }

    void finish(std::vector<std::string>&) override {}

  private:
    void channelInserted(std::size_t) override {}

    std::optional<double> skipped_seconds_;
};

class KeyframesEncoder final : public EncoderBase {
  public:
    using EncoderBase::EncoderBase;
    using EncoderBase::push;

    void start(const std::vector<facs::AuActivation>& player_holds,
               std::optional<double> base_seconds) override {
        EncoderBase::start(player_holds, base_seconds);
        key_seconds_ = base_seconds;
        segment_.clear();
    }

    void push(double seconds, std::span<const float> values,
              std::vector<std::string>& out) override {
        segment_.push_back({seconds, std::vector<float>(values.begin(), values.end())});
        if (!key_seconds_) {
            // Nothing on the player to interpolate from: the first frame is a key frame at once.
            emit(planSegment().value(), out);
            return;
        }
        if (segment_.size() > 1) {
            const bool too_long =
                seconds - *key_seconds_ > settings_.max_interval + kIntervalSlackSeconds;
            if (std::optional<Plan> plan = too_long ? std::nullopt : planSegment()) {
                plan_ = std::move(*plan);
                return;
            }
            // The new frame does not fit: the frame before it becomes the key frame.
            Frame last = std::move(segment_.back());
            segment_.pop_back();
            emit(plan_, out);
            segment_.push_back(std::move(last));
        }
        plan_ = planSegment().value();  // a single frame always has a plan
    }

    void finish(std::vector<std::string>& out) override {
        if (!segment_.empty()) emit(plan_, out);
    }

  private:
    void channelInserted(std::size_t index) override {
        for (Frame& frame : segment_)
            frame.values.insert(frame.values.begin() + static_cast<std::ptrdiff_t>(index), 0.0f);
        for (auto& change : plan_.changes)
            if (change.first >= index) ++change.first;
    }

    /// Rounding in the sum of frame intervals must not force an extra key frame.
    static constexpr double kIntervalSlackSeconds = 1e-9;

    struct Frame {
        double seconds;
        std::vector<float> values;
    };
    /// A key frame at the end of the segment: the channels that need a new value.
    struct Plan {
        std::vector<std::pair<std::size_t, int>> changes;
    };

    /// The key frame that ends the segment at its last frame, or nullopt when some channel cannot
    /// stay within the tolerance at every frame of the segment either way (held, or interpolated
    /// to its quantised value). A single frame always has a plan.
    std::optional<Plan> planSegment() const {
        const double tolerance = settings_.tolerance;
        const Frame& end = segment_.back();
        const double start = key_seconds_.value_or(end.seconds);
        const double span = end.seconds - start;
        const bool single = segment_.size() == 1;
        Plan plan;
        for (std::size_t c = 0; c < channels_.size(); ++c) {
            const double from = player_[c];
            bool hold_fits = true;
            for (const Frame& frame : segment_)
                if (std::abs(from - frame.values[c]) > tolerance) hold_fits = false;
            if (hold_fits) continue;
            const int q = quantise(end.values[c]);
            const double to = static_cast<double>(q) / 100.0;
            bool update_fits = true;
            for (const Frame& frame : segment_) {
                const double t = span > 0.0 ? (frame.seconds - start) / span : 1.0;
                if (std::abs(from + (to - from) * t - frame.values[c]) > tolerance)
                    update_fits = false;
            }
            if (!update_fits && !single) return std::nullopt;
            if (!playerHas(c, q)) plan.changes.emplace_back(c, q);
        }
        return plan;
    }

    void emit(const Plan& plan, std::vector<std::string>& out) {
        const double seconds = segment_.back().seconds;
        send(seconds, plan.changes, out);
        key_seconds_ = seconds;
        segment_.clear();
    }

    std::optional<double> key_seconds_;  ///< time of the last key frame the player has
    std::vector<Frame> segment_;         ///< frames since then, up to the candidate key frame
    Plan plan_;                          ///< the key frame for segment_.back()
};

/// The live mode: causal. At each frame, the player's prediction from the live frames it already
/// has (LivePredictor, the player's own code) is compared with the source; when some AU misses
/// by more than the tolerance, a frame goes out at once with that AU's quantised value, and with
/// every AU that misses by more than kPiggybackShare of the tolerance (cheaper now, in a packet
/// that is sent anyway, than in a packet of its own later).
class LiveEncoder final : public EncoderBase {
  public:
    using EncoderBase::EncoderBase;
    using EncoderBase::push;

    static constexpr double kPiggybackShare = 0.5;

    void start(const std::vector<facs::AuActivation>& player_holds,
               std::optional<double> base_seconds) override {
        EncoderBase::start(player_holds, base_seconds);
        predictor_ = LivePredictor();
        previous_seconds_.reset();
        if (!player_holds.empty()) predictor_.receive(base_seconds.value_or(0.0), holds());
        last_sent_seconds_ = base_seconds;
    }

    void push(double seconds, std::span<const float> values,
              std::vector<std::string>& out) override {
        std::vector<double> errors(channels_.size(), 0.0);
        bool miss = false;
        for (std::size_t c = 0; c < channels_.size(); ++c) {
            const float shown = predictor_.valueAt(channels_[c].au, channels_[c].side, seconds);
            errors[c] = std::abs(static_cast<double>(shown) - values[c]);
            if (errors[c] > settings_.tolerance) miss = true;
        }
        // Causal, so the next frame's time is guessed from the last interval: a packet goes out
        // at the last frame before the gap would pass max_interval.
        const double next_seconds =
            previous_seconds_ ? 2.0 * seconds - *previous_seconds_ : seconds;
        previous_seconds_ = seconds;
        const bool keepalive = last_sent_seconds_ && next_seconds - *last_sent_seconds_ >
                                                         settings_.max_interval + kSlackSeconds;
        if (!miss && !keepalive) return;
        std::vector<facs::AuActivation> samples;
        for (std::size_t c = 0; c < channels_.size(); ++c)
            if (errors[c] > settings_.tolerance * kPiggybackShare)
                samples.push_back({channels_[c].au,
                                   static_cast<float>(quantise(values[c])) / 100.0f,
                                   channels_[c].side});
        dropOverlappingSides(samples);
        out.push_back(timedPacket(seconds, samples));
        predictor_.receive(seconds, samples);
        last_sent_seconds_ = seconds;
        sent_any_ = true;
    }

    void finish(std::vector<std::string>&) override {}

  private:
    void channelInserted(std::size_t) override {}

    /// The notation forbids a both-sides token beside a one-side token of the same AU; a sample
    /// of one replaces the other on the player anyway, so the one at 0 is left out (a valid
    /// source never has both on at once; if it did, the both-sides value would be kept).
    static void dropOverlappingSides(std::vector<facs::AuActivation>& samples) {
        std::vector<facs::AuActivation> kept;
        for (const facs::AuActivation& unit : samples) {
            const auto conflicting = std::find_if(kept.begin(), kept.end(), [&](const auto& k) {
                return k.au == unit.au && k.side != unit.side &&
                       (k.side == facs::Side::Both || unit.side == facs::Side::Both);
            });
            if (conflicting == kept.end()) {
                kept.push_back(unit);
            } else if (conflicting->intensity <= 0.0f ||
                       (unit.side == facs::Side::Both && unit.intensity > 0.0f)) {
                *conflicting = unit;
            }
        }
        samples = std::move(kept);
    }

    /// Rounding in sums of frame intervals must not force an extra packet.
    static constexpr double kSlackSeconds = 1e-9;

    LivePredictor predictor_;
    std::optional<double> last_sent_seconds_;
    std::optional<double> previous_seconds_;
};

}  // namespace

std::vector<float> channelValues(const std::vector<AuChannel>& channels,
                                 const std::vector<facs::AuActivation>& aus) {
    std::vector<float> values(channels.size(), 0.0f);
    for (const facs::AuActivation& unit : aus)
        for (std::size_t c = 0; c < channels.size(); ++c)
            if (channels[c].au == unit.au && channels[c].side == unit.side)
                values[c] = unit.intensity;
    return values;
}

double AuTrack::frameInterval() const {
    if (seconds.size() < 2) return 0.0;
    return (seconds.back() - seconds.front()) / static_cast<double>(seconds.size() - 1);
}

double AuTrack::durationSeconds() const {
    return frameInterval() * static_cast<double>(seconds.size());
}

std::vector<float> AuTrack::valuesOf(const std::vector<facs::AuActivation>& aus) const {
    return channelValues(channels, aus);
}

std::vector<double> frameTimes(const StreamSource& source, std::optional<double> rate_hz) {
    std::vector<double> times(source.frames.size(), 0.0);
    if (rate_hz) {
        if (!(*rate_hz > 0.0) || !std::isfinite(*rate_hz))
            throw SourceError(source.origin + ": the rate must be a positive number of frames/s");
        for (std::size_t i = 0; i < times.size(); ++i) times[i] = static_cast<double>(i) / *rate_hz;
        return times;
    }
    if (!source.timed)
        throw SourceError(source.origin +
                          ": a script has no timestamps; give it a rate (--rate HZ)");
    for (std::size_t i = 0; i < times.size(); ++i) times[i] = source.frames[i].seconds;
    return times;
}

AuTrack trackOf(const StreamSource& source, std::vector<double> seconds) {
    if (seconds.size() != source.frames.size())
        throw SourceError(source.origin + ": " + std::to_string(seconds.size()) + " times for " +
                          std::to_string(source.frames.size()) + " frames");
    std::vector<std::vector<facs::AuActivation>> frames;
    frames.reserve(source.frames.size());
    AuTrack track;
    for (const SourceFrame& frame : source.frames) {
        try {
            frames.push_back(facs::parseExpression(frame.packet).units);
        } catch (const facs::NotationError& error) {
            throw SourceError(source.origin + ":" + std::to_string(frame.line) + ": packet '" +
                              frame.packet + "' is not an AU set: " + error.reason());
        }
        for (const facs::AuActivation& unit : frames.back()) {
            const AuChannel channel{unit.au, unit.side};
            if (std::find(track.channels.begin(), track.channels.end(), channel) ==
                track.channels.end())
                track.channels.push_back(channel);
        }
    }
    std::sort(track.channels.begin(), track.channels.end(), channelLess);
    track.seconds = std::move(seconds);
    track.values.reserve(frames.size());
    for (const std::vector<facs::AuActivation>& aus : frames)
        track.values.push_back(channelValues(track.channels, aus));
    return track;
}

std::string_view serverFieldName(ServerField field) {
    switch (field) {
        case ServerField::Host:
            return "host";
        case ServerField::Port:
            return "port";
        case ServerField::Window:
            return "window";
        case ServerField::Rate:
            return "rate";
        case ServerField::MaxClients:
            return "max clients";
        case ServerField::Threads:
            return "threads";
        case ServerField::AckTimeout:
            return "acknowledgement timeout";
        case ServerField::Coalesce:
            return "coalesce";
        case ServerField::Mode:
            return "mode";
        case ServerField::Tolerance:
            return "tolerance";
        case ServerField::Step:
            return "step";
        case ServerField::MaxInterval:
            return "max interval";
    }
    return "setting";
}

std::string describeProblems(const std::vector<ServerProblem>& problems) {
    return describeAll(problems, serverFieldName);
}

std::vector<ServerProblem> validate(const EncoderSettings& settings) {
    std::vector<ServerProblem> problems;
    if (!(settings.tolerance > 0.0 && settings.tolerance <= 1.0))
        problems.push_back(
            {ServerField::Tolerance,
             shortestNumber(settings.tolerance) + " is outside (0, 1] (intensity units)",
             std::nullopt});
    if (settings.step_hundredths < 1 || settings.step_hundredths > 100)
        problems.push_back({ServerField::Step,
                            shortestNumber(settings.step_hundredths / 100.0) +
                                " is outside 0.01..1 in whole hundredths",
                            std::nullopt});
    if (settings.mode == StreamMode::Live && settings.tolerance > 0.0 &&
        settings.tolerance * 200.0 < settings.step_hundredths)
        problems.push_back({ServerField::Tolerance,
                            shortestNumber(settings.tolerance) +
                                " is below half the quantisation step " +
                                shortestNumber(settings.step_hundredths / 100.0) +
                                ": the live mode could not keep the player within it",
                            std::nullopt});
    if (!(settings.max_interval > 0.0 &&
          settings.max_interval <= EncoderSettings::kMaxIntervalSeconds))
        problems.push_back({ServerField::MaxInterval,
                            shortestNumber(settings.max_interval) + " is outside (0, 60] seconds",
                            std::nullopt});
    return problems;
}

void applyChanges(std::vector<facs::AuActivation>& state,
                  const std::vector<facs::AuActivation>& changes) {
    for (const facs::AuActivation& change : changes) {
        std::erase_if(state, [&](const facs::AuActivation& unit) {
            return unit.au == change.au && overlaps(unit.side, change.side);
        });
        if (change.intensity > 0.0f) state.push_back(change);
    }
    std::sort(state.begin(), state.end(), [](const auto& a, const auto& b) {
        return channelLess({a.au, a.side}, {b.au, b.side});
    });
}

std::unique_ptr<StreamEncoder> makeEncoder(const EncoderSettings& settings,
                                           std::vector<AuChannel> channels) {
    if (const std::vector<ServerProblem> problems = validate(settings); !problems.empty())
        throw std::invalid_argument("invalid encoder settings: " + describeProblems(problems));
    std::sort(channels.begin(), channels.end(), channelLess);
    switch (settings.mode) {
        case StreamMode::Changes:
            return std::make_unique<ChangesEncoder>(settings, std::move(channels));
        case StreamMode::Keyframes:
            return std::make_unique<KeyframesEncoder>(settings, std::move(channels));
        case StreamMode::Live:
            return std::make_unique<LiveEncoder>(settings, std::move(channels));
        case StreamMode::Full:
            break;
    }
    throw std::invalid_argument("the full mode sends the paper's packets and needs no encoder");
}

StreamDecoder::KeyFrame StreamDecoder::paper(const facs::Expression& packet) {
    state_ = packet.units;
    return {state_, paper_duration_, std::nullopt};
}

void StreamDecoder::accept(const ExtensionPacket& packet) {
    if (mode_)
        throw DecodeError("the server accepted a mode twice ('" +
                          std::string(streamModeName(*mode_)) + "', then '" +
                          std::string(streamModeName(packet.mode)) + "')");
    mode_ = packet.mode;
    last_seconds_ = packet.seconds;
    // Live: the face the paper packets left is where prediction starts.
    if (mode_ == StreamMode::Live && !state_.empty())
        predictor_.receive(packet.seconds.value_or(0.0), state_);
}

StreamDecoder::KeyFrame StreamDecoder::timed(const ExtensionPacket& packet) {
    if (!mode_ || *mode_ == StreamMode::Full)
        throw DecodeError(
            "a timed frame, but the server has not accepted the changes, keyframes or live mode");
    const double seconds = packet.seconds.value_or(0.0);
    if (last_seconds_ && seconds < *last_seconds_)
        throw DecodeError("timed frame at " + formatMilliseconds(seconds) +
                          " s is before the previous one at " + formatMilliseconds(*last_seconds_) +
                          " s");
    const double since = last_seconds_ ? seconds - *last_seconds_ : 0.0;
    last_seconds_ = seconds;
    if (*mode_ == StreamMode::Live) {
        // Shown on arrival, at once; the predictor carries the face on until the next one.
        predictor_.receive(seconds, packet.aus);
        state_ = predictor_.at(seconds);
        return {state_, Clock::duration::zero(), seconds};
    }
    applyChanges(state_, packet.aus);
    return {state_, toDuration(since), seconds};
}

Fidelity summariseErrors(std::vector<double> errors) {
    Fidelity fidelity;
    if (errors.empty()) return fidelity;
    double sum = 0.0;
    for (double error : errors) {
        sum += error;
        fidelity.max_abs_error = std::max(fidelity.max_abs_error, error);
    }
    fidelity.samples = errors.size();
    fidelity.mean_abs_error = sum / static_cast<double>(errors.size());
    const std::size_t rank = (errors.size() * 95) / 100;
    std::nth_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(rank),
                     errors.end());
    fidelity.p95_abs_error = errors[std::min(rank, errors.size() - 1)];
    return fidelity;
}

namespace {

/// The live mode, every packet there when sent: at each frame's time the player shows every live
/// frame up to that time, and predicts from them (paper packets before the accept included).
Fidelity liveFidelity(const AuTrack& track, const std::vector<WireEvent>& events,
                      Clock::duration paper_duration) {
    StreamDecoder decoder(paper_duration);
    std::size_t next = 0;
    std::vector<double> errors;
    errors.reserve(track.frameCount() * track.channels.size());
    std::size_t paper_index = 0;
    for (std::size_t i = 0; i < track.frameCount(); ++i) {
        const double now = track.seconds[i];
        while (next < events.size()) {
            const WireEvent& event = events[next];
            if (event.kind == WireEvent::Kind::Error) throw DecodeError(event.reason);
            if (event.kind == WireEvent::Kind::Data) {
                if (paper_index > i) break;  // a paper packet stands for the next frame
                decoder.paper(event.expression);
                ++paper_index;
            } else if (event.kind == WireEvent::Kind::Extension) {
                if (event.extension.type == ExtensionPacket::Type::Accept) {
                    decoder.accept(event.extension);
                } else if (event.extension.type == ExtensionPacket::Type::Timed) {
                    if (event.extension.seconds.value_or(0.0) > now) break;
                    decoder.timed(event.extension);
                }
            }
            ++next;
        }
        for (std::size_t c = 0; c < track.channels.size(); ++c)
            errors.push_back(std::abs(static_cast<double>(decoder.predictor().valueAt(
                                          track.channels[c].au, track.channels[c].side, now)) -
                                      track.values[i][c]));
    }
    return summariseErrors(std::move(errors));
}

}  // namespace

Fidelity measureFidelity(const AuTrack& track, std::string_view server_bytes,
                         Clock::duration paper_duration) {
    PacketAssembler assembler(Sender::Server);
    std::vector<WireEvent> events = assembler.feed(server_bytes);
    assembler.finish(events);
    for (const WireEvent& event : events)
        if (event.kind == WireEvent::Kind::Extension &&
            event.extension.type == ExtensionPacket::Type::Accept &&
            event.extension.mode == StreamMode::Live)
            return liveFidelity(track, events, paper_duration);
    StreamDecoder decoder(paper_duration);
    struct Key {
        Transition transition;
        double source_seconds;
    };
    std::vector<Key> keys;
    std::size_t paper_index = 0;
    for (const WireEvent& event : events) {
        if (event.kind == WireEvent::Kind::Error) throw DecodeError(event.reason);
        if (event.kind == WireEvent::Kind::Control) continue;  // {-2}
        if (event.kind == WireEvent::Kind::Data) {
            StreamDecoder::KeyFrame key = decoder.paper(event.expression);
            const std::size_t frame = std::min(paper_index++, track.frameCount() - 1);
            keys.push_back({{track.valuesOf(key.aus), key.duration}, track.seconds[frame]});
        } else if (event.extension.type == ExtensionPacket::Type::Accept) {
            decoder.accept(event.extension);
        } else if (event.extension.type == ExtensionPacket::Type::Timed) {
            StreamDecoder::KeyFrame key = decoder.timed(event.extension);
            keys.push_back({{track.valuesOf(key.aus), key.duration}, *key.seconds});
        } else {
            throw DecodeError("a hello from the server: " + event.text);
        }
    }

    Fidelity fidelity;
    const std::size_t width = track.channels.size();
    if (track.frameCount() == 0 || width == 0) return fidelity;
    // The player has every key frame at once: the chain runs back to back from the first, and
    // source time t is on screen at the moment the first key frame is reached plus (t - its time).
    const Clock::time_point origin{};
    TransitionChain chain(width);
    std::size_t next_key = 0;
    const TransitionChain::NextKeyFrame next = [&]() -> std::optional<Transition> {
        if (next_key >= keys.size()) return std::nullopt;
        return keys[next_key++].transition;
    };
    double offset = 0.0;
    if (!keys.empty()) {
        offset = std::chrono::duration<double>(keys.front().transition.duration).count() -
                 keys.front().source_seconds;
        chain.advance(origin, next, {});
    }
    const std::vector<float> neutral(width, 0.0f);
    std::vector<double> errors;
    errors.reserve(track.frameCount() * width);
    for (std::size_t i = 0; i < track.frameCount(); ++i) {
        const double at = track.seconds[i] + offset;
        const std::vector<float>* played = &neutral;
        if (!keys.empty() && at >= 0.0) {
            chain.advance(origin + toDuration(at), next, {});
            played = &chain.values();
        }
        for (std::size_t c = 0; c < width; ++c)
            errors.push_back(std::abs(static_cast<double>((*played)[c]) - track.values[i][c]));
    }
    return summariseErrors(std::move(errors));
}

double EncodingReport::bitsPerSecond() const {
    return duration_seconds > 0.0 ? 8.0 * static_cast<double>(bytes()) / duration_seconds : 0.0;
}

double EncodingReport::bitsPerSecondWithOverhead(double overhead_bytes) const {
    if (!(duration_seconds > 0.0)) return 0.0;
    return 8.0 * (static_cast<double>(bytes()) + overhead_bytes * static_cast<double>(packets())) /
           duration_seconds;
}

EncodingReport encodeStream(const StreamSource& source, const AuTrack& track,
                            const EncoderSettings& settings) {
    if (const std::vector<ServerProblem> problems = validate(settings); !problems.empty())
        throw std::invalid_argument(describeProblems(problems));
    if (track.frameCount() != source.frames.size())
        throw std::invalid_argument("the track does not belong to the source");
    EncodingReport report;
    report.settings = settings;
    report.frames = track.frameCount();
    report.channels = track.channels.size();
    report.duration_seconds = track.durationSeconds();
    std::vector<std::string> data;
    std::vector<double> data_seconds;
    // Every packet as sent, and when: for the modelled delay.
    std::vector<std::string> sent;
    std::vector<double> sent_seconds;
    const double first_seconds = track.frameCount() ? track.seconds.front() : 0.0;
    if (settings.mode == StreamMode::Full) {
        for (std::size_t i = 0; i < source.frames.size(); ++i) {
            data.push_back(source.frames[i].packet);
            data_seconds.push_back(track.seconds[i]);
            sent.push_back(source.frames[i].packet);
            sent_seconds.push_back(track.seconds[i]);
        }
    } else {
        const std::string accept = acceptPacket(settings.mode, std::nullopt);
        report.server_bytes += accept;
        ++report.control_packets;
        report.control_bytes += accept.size();
        const std::string hello = helloPacket({settings.mode});
        ++report.upstream_packets;
        report.upstream_bytes += hello.size();
        std::unique_ptr<StreamEncoder> encoder = makeEncoder(settings, track.channels);
        encoder->start({}, std::nullopt);
        sent.push_back(accept);
        sent_seconds.push_back(first_seconds);
        for (std::size_t i = 0; i < track.frameCount(); ++i) {
            encoder->push(track.seconds[i], track.values[i], data);
            while (sent.size() - 1 < data.size()) {
                sent.push_back(data[sent.size() - 1]);
                sent_seconds.push_back(track.seconds[i]);
            }
        }
        encoder->finish(data);
        const double last_seconds = track.frameCount() ? track.seconds.back() : 0.0;
        while (sent.size() - 1 < data.size()) {
            sent.push_back(data[sent.size() - 1]);
            sent_seconds.push_back(last_seconds);
        }
        for (const std::string& packet : data)
            data_seconds.push_back(
                parseExtensionBody(std::string_view(packet).substr(1, packet.size() - 2))
                    .seconds.value_or(0.0));
    }
    for (std::size_t i = 0; i < data.size(); ++i) {
        report.server_bytes += data[i];
        report.data_bytes += data[i].size();
        if (i > 0)
            report.max_key_interval_seconds =
                std::max(report.max_key_interval_seconds, data_seconds[i] - data_seconds[i - 1]);
    }
    report.data_packets = data.size();
    const std::string_view end = controlPacket(ControlCode::EndOfTransmission);
    report.server_bytes += end;
    ++report.control_packets;
    report.control_bytes += end.size();
    const std::string_view ack = controlPacket(ControlCode::Ack);
    report.upstream_packets += report.data_packets;
    report.upstream_bytes += report.data_packets * ack.size();
    report.fidelity =
        measureFidelity(track, report.server_bytes, toDuration(track.frameInterval()));
    report.latency = measurePlayback(track, arrivalsOf(sent, sent_seconds), first_seconds,
                                     toDuration(track.frameInterval()), settings.tolerance)
                         .latency;
    return report;
}

}  // namespace facsimile::stream
