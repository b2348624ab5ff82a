#include "stream/player.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <utility>

#include "stream/interpolation.hpp"
#include "stream/nats_stream.hpp"
#include "stream/number_format.hpp"

namespace facsimile::stream {

namespace {

std::string problemList(const std::vector<SettingsProblem>& problems) {
    return "invalid player settings: " + describeAll(problems, playerFieldName);
}

/// "7 is outside 1..5" with an optional unit after the value.
std::string outside(int value, int low, int high, const char* unit = "") {
    return std::to_string(value) + unit + " is outside " + std::to_string(low) + ".." +
           std::to_string(high);
}

}  // namespace

std::size_t PlayerSettings::resumeFill() const {
    if (buffer_size <= 0 || threshold_percent <= 0) return 0;
    return static_cast<std::size_t>(buffer_size) * static_cast<std::size_t>(threshold_percent) /
           100;
}

std::string_view playerFieldName(PlayerField field) {
    switch (field) {
        case PlayerField::Scheme:
            return "scheme";
        case PlayerField::Host:
            return "host";
        case PlayerField::Port:
            return "port";
        case PlayerField::Subject:
            return "subject";
        case PlayerField::BufferSize:
            return "buffer size";
        case PlayerField::PlayerBufferSize:
            return "player buffer size";
        case PlayerField::Speed:
            return "player speed";
        case PlayerField::Threshold:
            return "server buffer threshold";
        case PlayerField::Rules:
            return "rules";
        case PlayerField::Mixer:
            return "mixer";
        case PlayerField::Link:
            return "link speed";
        case PlayerField::Extensions:
            return "extensions";
        case PlayerField::SilenceTimeout:
            return "silence timeout";
        case PlayerField::AckEvery:
            return "ack every";
        case PlayerField::AckDelay:
            return "ack delay";
        case PlayerField::Library:
            return "AU library";
        case PlayerField::Continuation:
            return "continuation";
    }
    return "setting";
}

std::vector<SettingsProblem> validate(const PlayerSettings& settings) {
    std::vector<SettingsProblem> problems;
    auto problem = [&](PlayerField field, std::string message,
                       std::optional<PlayerField> related = std::nullopt) {
        problems.push_back({field, std::move(message), related});
    };
    if (!findKeyFrameSource(settings.scheme))
        problem(PlayerField::Scheme,
                "'" + settings.scheme + "' is not a known source (known: " + knownSchemes() + ")");
    if (settings.host.empty()) problem(PlayerField::Host, "is empty");
    if (const KeyFrameSourceKind* kind = findKeyFrameSource(settings.scheme);
        kind && kind->takes_subject)
        if (const std::string why = subjectProblem(settings.subject); !why.empty())
            problem(PlayerField::Subject, "'" + settings.subject + "': " + why);
    if (settings.port < 1 || settings.port > 65535)
        problem(PlayerField::Port, outside(settings.port, 1, 65535));
    if (settings.buffer_size < 1 || settings.buffer_size > PlayerSettings::kMaxBufferSize)
        problem(PlayerField::BufferSize,
                outside(settings.buffer_size, 1, PlayerSettings::kMaxBufferSize, " packets"));
    if (settings.player_buffer_size < 1)
        problem(PlayerField::PlayerBufferSize,
                std::to_string(settings.player_buffer_size) + " must be at least 1");
    else if (settings.player_buffer_size > settings.buffer_size && settings.buffer_size >= 1)
        problem(PlayerField::PlayerBufferSize,
                std::to_string(settings.player_buffer_size) + " is larger than {related} " +
                    std::to_string(settings.buffer_size),
                PlayerField::BufferSize);
    if (settings.speed_ms < 1 || settings.speed_ms > 1000)
        problem(PlayerField::Speed, outside(settings.speed_ms, 1, 1000, " ms"));
    if (settings.threshold_percent < 1 || settings.threshold_percent > 100)
        problem(PlayerField::Threshold, outside(settings.threshold_percent, 1, 100, "%"));
    if (!(settings.link_bits_per_second > 0.0)) problem(PlayerField::Link, "must be positive");
    if (!(settings.silence_timeout_seconds >= 0.0 &&
          settings.silence_timeout_seconds <= PlayerSettings::kMaxSilenceTimeoutSeconds))
        problem(PlayerField::SilenceTimeout,
                shortestNumber(std::clamp(settings.silence_timeout_seconds, -1e9, 1e9)) +
                    " s is outside 0.." +
                    shortestNumber(PlayerSettings::kMaxSilenceTimeoutSeconds) +
                    " s (0 never times out)");
    if (settings.ack_every < 1 || settings.ack_every > PlayerSettings::kMaxAckEvery)
        problem(PlayerField::AckEvery,
                outside(settings.ack_every, 1, PlayerSettings::kMaxAckEvery, " packets"));
    if (!(settings.ack_delay_seconds > 0.0 &&
          settings.ack_delay_seconds <= PlayerSettings::kMaxAckDelaySeconds))
        problem(PlayerField::AckDelay,
                shortestNumber(std::clamp(settings.ack_delay_seconds, -1e9, 1e9)) +
                    " s is outside (0, " + shortestNumber(PlayerSettings::kMaxAckDelaySeconds) +
                    "] s");
    for (StreamMode mode : settings.extensions)
        if (mode == StreamMode::Full)
            problem(PlayerField::Extensions,
                    "'full' is the paper's protocol, not an extension to offer (offer changes, "
                    "keyframes or live)");
    return problems;
}

SettingsError::SettingsError(std::vector<SettingsProblem> problems)
    : std::invalid_argument(problemList(problems)), problems_(std::move(problems)) {}

class Player::Impl {
  public:
    Impl(PlayerSettings settings_in, PlayerResources resources_in, const Clock& clock_in,
         std::optional<SessionContinuation> continuation_in)
        : continuation(std::move(continuation_in)),
          settings(std::move(settings_in)),
          resources(std::move(resources_in)),
          clock(clock_in),
          server(formatHostPort(settings.host, settings.port)),
          handoff(static_cast<std::size_t>(std::max(settings.player_buffer_size, 1))) {
        std::vector<SettingsProblem> problems = validate(settings);
        if (settings.use_rules && !resources.rules)
            problems.push_back(
                {PlayerField::Rules, "are enabled but none were loaded", std::nullopt});
        if (resources.library.channels().empty())
            problems.push_back({PlayerField::Library, "has no muscle channels", std::nullopt});
        if (continuation && continuation->activations.size() != resources.library.channels().size())
            problems.push_back(
                {PlayerField::Continuation,
                 "has " + std::to_string(continuation->activations.size()) + " activations for " +
                     std::to_string(resources.library.channels().size()) + " channels",
                 std::nullopt});
        if (!problems.empty()) throw SettingsError(std::move(problems));
        frame.activations.assign(resources.library.channels().size(), 0.0f);
        chain = TransitionChain(frame.activations.size());
        if (continuation) {
            // Jump to the earlier session's face at once: the first key frame starts from there.
            std::optional<Transition> first = Transition{continuation->activations, {}};
            chain.advance(clock.now(), [&] { return std::exchange(first, std::nullopt); }, {});
            frame.activations = chain.values();
        }
        source = findKeyFrameSource(settings.scheme)
                     ->make({settings, resources, handoff, journal, playout_observer});
    }

    ~Impl() {
        // The source goes first: its thread uses everything above it.
        source.reset();
    }

    void start() {
        if (started) throw std::logic_error("Player::start() called twice");
        started = true;
        journal.change([&](SessionJournal::State& s) {
            s.connection = ConnectionState::Connecting;
            s.log(LogDirection::Local, LogKind::Info,
                  continuation ? "reconnecting to " + server + " (session " +
                                     std::to_string(continuation->session) +
                                     ") after: " + continuation->reason
                               : "connecting to " + server);
        });
        source->start();
    }

    void requestStop() {
        if (!started || stop_requested) return;
        stop_requested = true;
        chain.halt();
        frame.current_frame_state = 0;
        journal.change([](SessionJournal::State& s) { s.current_frame_state = 0; });
        source->requestStop();
    }

    // ---- Playback Controller (main thread) --------------------------------------------------
    const PlaybackFrame& update() {
        const Clock::time_point now = clock.now();
        frame.reached.clear();
        bool drained = false;
        bool popped = false;
        journal.changeIf([&](SessionJournal::State& s) {
            if (stop_requested) {
                chain.halt();
            } else {
                const TransitionChain::NextKeyFrame next = [&]() -> std::optional<Transition> {
                    bool now_empty = false;
                    std::optional<KeyFrame> key = handoff.pop(now_empty);
                    if (!key) return std::nullopt;
                    popped = true;
                    if (now_empty) drained = true;  // player_buffer_state -> 0
                    s.recordFill(handoff.size());
                    frame.key_frame = key->canonical;
                    current_name = key->name;
                    current_bytes = key->bytes;
                    current_refined = key->refined;
                    takeLive(*key, now);
                    return Transition{std::move(key->muscles), key->duration};
                };
                const TransitionChain::Reached reached =
                    [&](Clock::time_point start, Clock::time_point, Clock::time_point seen) {
                        ++s.counters.packets_played;
                        s.stats.recordPlayed(frame.key_frame, current_name, current_bytes,
                                             secondsBetween(start, seen));
                        s.statsChanged();
                        frame.reached.push_back(frame.key_frame);
                    };
                chain.advance(now, next, reached);
                frame.activations = chain.values();
                showPrediction(now);
                frame.progress = chain.progress();
            }
            frame.current_frame_state = chain.interpolating() ? 1 : 0;
            // Progress moves every frame; readers only care when a key frame starts or ends.
            const bool changed = s.current_frame_state != frame.current_frame_state ||
                                 !frame.reached.empty() || s.key_frame != frame.key_frame || popped;
            s.current_frame_state = frame.current_frame_state;
            s.progress = frame.progress;
            s.key_frame = frame.key_frame;
            s.refined = current_refined;
            return changed;
        });
        if (drained && !stop_requested) source->handoffDrained();
        return frame;
    }

    /// A live frame: from now on the face follows its prediction, on a clock that maps the
    /// frame's source time to the moment it was taken (the earliest such mapping holds, so a
    /// frame that comes late is shown late, not the stream slowed).
    void takeLive(const KeyFrame& key, Clock::time_point now) {
        if (!key.live) {
            live.reset();
            return;
        }
        live = key.live;
        const Clock::time_point zero = now - std::chrono::round<Clock::duration>(
                                                 std::chrono::duration<double>(key.source_seconds));
        live_zero = live_zero ? std::min(*live_zero, zero) : zero;
        predicted_aus.clear();
    }

    /// Live: between frames the face shows what the predictor says for now (the AU set evaluated
    /// through the library as a received frame is), while some AU is extrapolated.
    void showPrediction(Clock::time_point now) {
        if (!live || !live_zero) return;
        const double source = secondsBetween(*live_zero, now);
        if (!live->moving(source) && predicted_aus.empty()) return;
        std::vector<facs::AuActivation> aus = live->at(source);
        if (aus != predicted_aus) {
            predicted_aus = aus;
            try {
                predicted_muscles = prediction_evaluator.evaluate(std::move(aus)).key.muscles;
            } catch (const std::exception&) {
                return;  // the reader evaluated the same AUs on arrival and logged why not
            }
        }
        if (predicted_muscles.size() == frame.activations.size())
            frame.activations = predicted_muscles;
    }

    void fillIn(const SessionJournal::State& s, PlayerSnapshot& into) const {
        into.server = server;
        into.session = continuation ? continuation->session : 1;
        into.silence_timeout_seconds = settings.silence_timeout_seconds;
        into.receiver_capacity = static_cast<std::size_t>(settings.buffer_size);
        into.playout_fill = handoff.size();
        into.playout_capacity = static_cast<std::size_t>(settings.player_buffer_size);
        into.threshold_percent = settings.threshold_percent;
        into.resume_fill = settings.resumeFill();
        into.player_buffer_state = into.playout_fill == 0 ? 0 : 1;
        into.finished = finishedLocked(s);
    }

    bool finishedLocked(const SessionJournal::State& s) const {
        return isTerminal(s.connection) && s.receiver_fill == 0 && handoff.empty() &&
               s.current_frame_state == 0;
    }

    void refresh(PlayerSnapshot& into) const {
        journal.copyInto(into, [&](const SessionJournal::State& s, PlayerSnapshot& snapshot) {
            fillIn(s, snapshot);
        });
    }

    // ---- configuration (immutable after construction) ---------------------------------------
    const std::optional<SessionContinuation> continuation;
    const PlayerSettings settings;
    const PlayerResources resources;
    const Clock& clock;  ///< read by the owner's thread only
    const std::string server;
    PlayoutObserver playout_observer;  ///< set before start()

    // ---- shared: each thread-safe -------------------------------------------------------------
    SessionJournal journal;
    KeyFrameHandoff handoff;
    std::unique_ptr<KeyFrameSource> source;

    // ---- the owner's (main) thread only -------------------------------------------------------
    bool started = false;
    bool stop_requested = false;
    PlaybackFrame frame;
    TransitionChain chain{0};
    std::string current_name;
    std::string current_refined;
    std::size_t current_bytes = 0;
    // Live prediction between frames.
    std::optional<LivePredictor> live;
    std::optional<Clock::time_point> live_zero;  ///< the controller's time of source time 0
    std::vector<facs::AuActivation> predicted_aus;
    std::vector<float> predicted_muscles;
    KeyFrameEvaluator prediction_evaluator{settings, resources};
};

Player::Player(PlayerSettings settings, PlayerResources resources, const Clock& clock)
    : impl_(
          std::make_unique<Impl>(std::move(settings), std::move(resources), clock, std::nullopt)) {}

Player::Player(PlayerSettings settings, PlayerResources resources, const Clock& clock,
               SessionContinuation continuation)
    : impl_(std::make_unique<Impl>(std::move(settings), std::move(resources), clock,
                                   std::move(continuation))) {}

std::unique_ptr<Player> Player::reconnect() const {
    SessionContinuation next;
    next.session = (impl_->continuation ? impl_->continuation->session : 1) + 1;
    impl_->journal.read([&](const SessionJournal::State& s) {
        next.reason = s.last_error.empty()
                          ? "the session was " + std::string(connectionStateName(s.connection))
                          : s.last_error;
    });
    next.activations = impl_->frame.activations;
    return std::make_unique<Player>(impl_->settings, impl_->resources, impl_->clock,
                                    std::move(next));
}

Player::~Player() = default;

void Player::start() {
    impl_->start();
}

void Player::requestStop() {
    impl_->requestStop();
}

void Player::stop() {
    impl_->requestStop();
    impl_->source->join();
}

bool Player::done() const {
    return impl_->source->done();
}

const PlaybackFrame& Player::update() {
    return impl_->update();
}

const PlaybackFrame& Player::frame() const {
    return impl_->frame;
}

std::map<std::string, float> Player::activationsByName() const {
    std::map<std::string, float> result;
    const auto& channels = impl_->resources.library.channels().channels();
    for (std::size_t i = 0; i < channels.size(); ++i)
        result[channels[i].name] = impl_->frame.activations[i];
    return result;
}

const facs::ChannelSet& Player::channels() const {
    return impl_->resources.library.channels();
}

const PlayerSettings& Player::settings() const {
    return impl_->settings;
}

PlayerSnapshot Player::snapshot() const {
    PlayerSnapshot snapshot;
    impl_->refresh(snapshot);
    return snapshot;
}

void Player::refresh(PlayerSnapshot& snapshot) const {
    impl_->refresh(snapshot);
}

void Player::setPlayoutObserver(PlayoutObserver observer) {
    if (impl_->started) throw std::logic_error("Player::setPlayoutObserver() after start()");
    impl_->playout_observer = std::move(observer);
}

bool Player::finished() const {
    return impl_->journal.read(
        [&](const SessionJournal::State& s) { return impl_->finishedLocked(s); });
}

std::uint64_t Player::waitForChange(std::uint64_t seen_version,
                                    std::chrono::milliseconds timeout) const {
    return impl_->journal.waitForChange(seen_version, timeout);
}

std::string statisticsJson(const PlayerSnapshot& snapshot, const PlayerSettings& settings) {
    using nlohmann::ordered_json;
    ordered_json json;
    json["format"] = "facsimile.player-statistics";
    json["version"] = 1;
    json["settings"] = {
        {"server", snapshot.server},
        {"buffer_size", settings.buffer_size},
        {"player_buffer_size", settings.player_buffer_size},
        {"player_speed_ms", settings.speed_ms},
        {"server_buffer_threshold_percent", settings.threshold_percent},
        {"co_occurrence_rules", settings.use_rules},
        {"mixer", std::string(facs::mixerName(settings.mixer))},
        {"link_bits_per_second", settings.link_bits_per_second},
    };
    const SessionCounters& c = snapshot.counters;
    json["session"] = {
        {"state", std::string(connectionStateName(snapshot.connection))},
        {"error", snapshot.last_error},
        {"stream_mode", snapshot.stream_mode.empty() ? "full" : snapshot.stream_mode},
        {"seconds", snapshot.seconds},
        {"packets_received", c.packets_received},
        {"packets_played", c.packets_played},
        {"packets_rejected", c.packets_rejected},
        {"packets_discarded", c.packets_discarded},
        {"errors", c.errors},
        {"pauses", c.pauses},
        {"resumes", c.resumes},
        {"acks_sent", c.acks_sent},
        {"bytes_received", c.bytes_received},
        {"bytes_sent", c.bytes_sent},
    };
    ordered_json rows = ordered_json::array();
    for (const ExpressionStats& row : snapshot.expressions) {
        const double bps = row.bandwidthBitsPerSecond();
        rows.push_back({
            {"expression", row.expression},
            {"name", row.name},
            {"received", row.received},
            {"played", row.played},
            {"bytes_per_packet", row.bytesPerPacket()},
            {"mean_receive_seconds", row.meanReceiveSeconds()},
            {"mean_playback_seconds", row.meanPlaybackSeconds()},
            {"bandwidth_bits_per_second", bps},
            {"bandwidth_percent", bandwidthPercent(bps, settings.link_bits_per_second)},
        });
    }
    json["expressions"] = std::move(rows);
    return json.dump(2) + "\n";
}

}  // namespace facsimile::stream
