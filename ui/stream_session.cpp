#include "ui/stream_session.hpp"

#include <algorithm>
#include <chrono>
#include <set>

#include "stream/ingest_source.hpp"
#include "stream/source.hpp"
#include "ui/suite_state.hpp"

namespace facsimile::ui {

PausableClock::time_point PausableClock::now() const {
    auto real = std::chrono::steady_clock::now();
    std::lock_guard lock(mutex_);
    return (paused_ ? paused_at_ : real) - paused_total_;
}

bool PausableClock::paused() const {
    std::lock_guard lock(mutex_);
    return paused_;
}

void PausableClock::setPaused(bool paused) {
    std::lock_guard lock(mutex_);
    if (paused == paused_) return;
    auto real = std::chrono::steady_clock::now();
    if (paused) {
        paused_at_ = real;
    } else {
        paused_total_ += real - paused_at_;
    }
    paused_ = paused;
}

std::string_view figure4Label(stream::PlayerField field) {
    switch (field) {
        case stream::PlayerField::Scheme:
            return "Source";
        case stream::PlayerField::Host:
            return "IP Address";
        case stream::PlayerField::Port:
            return "Port";
        case stream::PlayerField::BufferSize:
            return "Buffer Size";
        case stream::PlayerField::PlayerBufferSize:
            return "Player Buffer Size";
        case stream::PlayerField::Speed:
            return "Player Speed";
        case stream::PlayerField::Threshold:
            return "Server Buffer Threshold";
        case stream::PlayerField::Rules:
            return "Use Co-Occurrence Rules";
        case stream::PlayerField::Mixer:
            return "Mixer";
        case stream::PlayerField::Link:
            return "Link";
        case stream::PlayerField::Extensions:
            return "Stream mode";
        case stream::PlayerField::SilenceTimeout:
            return "Silence Timeout";
        case stream::PlayerField::AckEvery:
            return "Ack Every";
        case stream::PlayerField::AckDelay:
            return "Ack Delay";
        case stream::PlayerField::Subject:
            return "Subject";
        case stream::PlayerField::Library:
            return "AU library";
        case stream::PlayerField::Continuation:
            return "Reconnect";
    }
    return "Setting";
}

std::string_view serverFieldLabel(stream::ServerField field) {
    switch (field) {
        case stream::ServerField::Host:
            return "Demo server address";
        case stream::ServerField::Port:
            return "Demo server port";
        case stream::ServerField::Window:
            return "Demo server window";
        case stream::ServerField::Rate:
            return "Demo pace (Player Speed)";
        case stream::ServerField::MaxClients:
            return "Demo server clients";
        case stream::ServerField::Threads:
            return "Demo server threads";
        case stream::ServerField::AckTimeout:
            return "Demo server acknowledgement timeout";
        case stream::ServerField::Coalesce:
            return "Demo server coalescing";
        case stream::ServerField::Mode:
            return "Stream mode";
        case stream::ServerField::Tolerance:
            return "Tolerance";
        case stream::ServerField::Step:
            return "Step";
        case stream::ServerField::MaxInterval:
            return "Max interval";
    }
    return "Setting";
}

namespace {

/// One status line for a failure to start or reconnect, each field by its panel label.
std::string startFailure(const char* what, const std::exception& error) {
    std::string message = std::string("Cannot ") + what + ":";
    if (const auto* settings = dynamic_cast<const stream::SettingsError*>(&error)) {
        for (const auto& problem : settings->problems())
            message += " " + problem.describe(figure4Label) + ";";
        return message;
    }
    if (const auto* server = dynamic_cast<const stream::ServerError*>(&error);
        server && !server->problems().empty()) {
        for (const auto& problem : server->problems())
            message += " " + problem.describe(serverFieldLabel) + ";";
        return message;
    }
    return message + " " + error.what();
}

}  // namespace

StreamSession::~StreamSession() {
    stop();
    // The window has closed: waiting here freezes nothing the user sees. Each player's stop
    // waits at most about 0.5 s for {-4}, longer only while a host name resolves.
    for (Retired& retired : retiring_) retired.player.reset();  // each player before its server
    retiring_.clear();
}

void StreamSession::retire(std::unique_ptr<stream::Player> player,
                           std::unique_ptr<stream::Server> server,
                           std::unique_ptr<stream::TrackerReceiver> receiver) {
    if (player) player->requestStop();
    if (!player && !server && !receiver) return;
    retiring_.push_back({std::move(player), std::move(server), std::move(receiver)});
    reap();
}

void StreamSession::reap() {
    // The last player retired speaks for a stopped session: take its final state before it goes.
    if (!player_ && !retiring_.empty() && retiring_.back().player &&
        retiring_.back().player->done())
        retiring_.back().player->refresh(snapshot_);
    std::erase_if(retiring_, [](Retired& retired) {
        if (retired.player && !retired.player->done()) return false;
        retired.player.reset();  // its thread has ended: no wait
        // The demo server's thread only closes sockets by now: it ends at once.
        if (retired.server) retired.server->stop();
        // A tracker's receiving thread wakes within its stop check (50 ms at most).
        if (retired.receiver) retired.receiver->stop();
        return true;
    });
}

bool StreamSession::start(SuiteState& state) {
    stop();
    snapshot_ = {};
    received_rate_.clear();
    try {
        // The fields stay as the user typed them; the player gets them with the offered mode
        // and, for the demo server, its address.
        stream::PlayerSettings player_settings = settings;
        if (encoding.mode != stream::StreamMode::Full) player_settings.extensions = {encoding.mode};
        if (use_demo_server) {
            // Any source `serve` takes (a script, a CSV, a tracker's recording or live feed), but
            // standard input, which the suite does not read.
            if (demo_source == "-")
                throw stream::SourceError(
                    "the suite does not read standard input: give the demo server a file or a "
                    "livelink:// or facsvatar:// address");
            stream::OpenedSource opened;
            if (demo_source.empty()) {
                opened.source = std::make_shared<stream::RecordedSource>(
                    stream::basicExpressionsSource(state.data.expressions));
            } else {
                stream::IngestOptions ingest;
                ingest.names = &state.data.expressions;
                const facs::AuLibrary& library = state.library;
                ingest.calibrated = [&library] {
                    std::set<int> aus;
                    for (const facs::AuEntry* entry : library.list())
                        if (!entry->key.isCombination()) aus.insert(entry->key.au());
                    return std::optional<std::set<int>>(std::move(aus));
                };
                opened = stream::openSource(demo_source, ingest, {});
            }
            demo_receiver_ = std::move(opened.receiver);
            stream::ServerSettings server_settings;
            server_settings.host = "127.0.0.1";
            server_settings.port = 0;  // any free port: several suites may run at once
            server_settings.loop = demo_loop;
            server_settings.encoding = encoding;
            // The extensions time their frames: an untimed script is paced at one packet per
            // Player Speed, the pace the paper's player shows it at.
            if (encoding.mode != stream::StreamMode::Full && !opened.source->timed())
                server_settings.rate_hz = 1000.0 / settings.speed_ms;
            demo_ = std::make_unique<stream::Server>(opened.source, server_settings);
            demo_->start();
            player_settings.scheme = "tcp";  // the demo server speaks the paper's protocol
            player_settings.host = "127.0.0.1";
            player_settings.port = demo_->port();
        }
        stream::PlayerResources resources{state.library, state.data.rules, state.data.expressions};
        idle_.emplace(state.model.rig, state.library);
        player_ = std::make_unique<stream::Player>(player_settings, std::move(resources), clock_);
        player_->start();
        player_->refresh(snapshot_);
        clock_.setPaused(false);
        started_ = clock_.now();
        state.setStatus("Connecting to " +
                        stream::formatHostPort(player_settings.host, player_settings.port) +
                        (use_demo_server ? " (the local demo server)" : ""));
        return true;
    } catch (const std::exception& e) {
        state.setStatus(startFailure("start", e), true);
    }
    retire(std::move(player_), std::move(demo_), std::move(demo_receiver_));
    return false;
}

void StreamSession::applyPreferences(const NetworkPreferences& p) {
    settings.host = p.host;
    settings.port = p.port;
    settings.buffer_size = p.buffer_size;
    settings.player_buffer_size = p.player_buffer_size;
    settings.speed_ms = p.speed_ms;
    settings.threshold_percent = p.threshold_percent;
    settings.use_rules = p.use_rules;
    settings.mixer = p.mixer == "maximum" ? facs::MixerKind::Maximum : facs::MixerKind::Average;
    settings.silence_timeout_seconds = p.silence_timeout_seconds;
    use_demo_server = p.demo_server;
    demo_loop = p.demo_loop;
    demo_source = p.demo_source;
    if (auto mode = stream::parseStreamMode(p.stream_mode)) encoding.mode = *mode;
    encoding.tolerance = p.tolerance;
}

NetworkPreferences StreamSession::preferences() const {
    NetworkPreferences p;
    p.host = settings.host;
    p.port = settings.port;
    p.buffer_size = settings.buffer_size;
    p.player_buffer_size = settings.player_buffer_size;
    p.speed_ms = settings.speed_ms;
    p.threshold_percent = settings.threshold_percent;
    p.use_rules = settings.use_rules;
    p.mixer = settings.mixer == facs::MixerKind::Maximum ? "maximum" : "average";
    p.demo_server = use_demo_server;
    p.demo_loop = demo_loop;
    p.demo_source = demo_source;
    p.stream_mode = std::string(stream::streamModeName(encoding.mode));
    p.tolerance = encoding.tolerance;
    p.silence_timeout_seconds = settings.silence_timeout_seconds;
    return p;
}

bool StreamSession::canReconnect() const {
    return player_ && snapshot_.connection == stream::ConnectionState::Failed;
}

bool StreamSession::reconnect(SuiteState& state) {
    if (!canReconnect()) return false;
    try {
        std::unique_ptr<stream::Player> next = player_->reconnect();
        next->start();
        retire(std::exchange(player_, std::move(next)), nullptr);
        player_->refresh(snapshot_);
        clock_.setPaused(false);
        state.setStatus("Reconnecting to " + snapshot_.server + " (session " +
                        std::to_string(snapshot_.session) + ")");
        return true;
    } catch (const std::exception& e) {
        state.setStatus(startFailure("reconnect", e), true);
        return false;
    }
}

void StreamSession::stop() {
    if (player_) player_->requestStop();
    retire(std::move(player_), std::move(demo_), std::move(demo_receiver_));
    clock_.setPaused(false);
}

void RateWindow::add(double seconds, std::uint64_t total_bytes) {
    if (!samples_.empty() && total_bytes < samples_.back().second) samples_.clear();
    samples_.emplace_back(seconds, total_bytes);
    while (samples_.size() > 2 && samples_[1].first <= seconds - window_) samples_.pop_front();
}

double RateWindow::bitsPerSecond() const {
    if (samples_.size() < 2) return 0.0;
    const double elapsed = samples_.back().first - samples_.front().first;
    if (!(elapsed > 0.0)) return 0.0;
    return static_cast<double>(samples_.back().second - samples_.front().second) * 8.0 / elapsed;
}

void StreamSession::togglePause() {
    clock_.setPaused(!clock_.paused());
}

void StreamSession::update(SuiteState& state) {
    // A stopped session's last words (stopped, what it discarded) still reach the panels.
    if (!player_ && !retiring_.empty() && retiring_.back().player)
        retiring_.back().player->refresh(snapshot_);
    reap();
    if (!player_) return;
    const stream::PlaybackFrame& frame = player_->update();
    auto previous = snapshot_.connection;
    player_->refresh(snapshot_);
    // Progress moves every frame without a new version; the controller's own value is current.
    snapshot_.interpolation_progress = frame.progress;
    received_rate_.add(
        std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(),
        snapshot_.counters.bytes_received);
    if (snapshot_.connection != previous) {
        bool failed = snapshot_.connection == stream::ConnectionState::Failed;
        std::string message = failed ? "Connection failed: " + snapshot_.last_error : summary();
        state.setStatus(message, failed);
    }
    if (frame.key_frame.empty()) return;
    // The player's channels are the library's, by name; put them on the face in rig order.
    const auto& channels = player_->channels().channels();
    std::vector<float> values(state.activations.size(), 0.0f);
    for (std::size_t i = 0; i < channels.size() && i < frame.activations.size(); ++i) {
        if (auto index = state.model.rig.channelIndex(channels[i].name))
            values[*index] = frame.activations[i];
    }
    if (idle_motion && idle_)
        idle_->apply(std::chrono::duration<double>(clock_.now() - started_).count(), values);
    if (values != state.activations) state.setActivations(values);
}

std::string StreamSession::summary() const {
    std::string text = std::string(stream::connectionStateName(snapshot_.connection));
    if (!snapshot_.server.empty() && snapshot_.connection != stream::ConnectionState::Idle) {
        text += " " + snapshot_.server;
    }
    if (clock_.paused() && player_) text += " (paused)";
    return text;
}

std::string StreamSession::demoAddress() const {
    return demo_ ? demo_->address() : std::string();
}

std::vector<stream::ClientStatus> StreamSession::demoClients() const {
    return demo_ ? demo_->clients() : std::vector<stream::ClientStatus>{};
}

}  // namespace facsimile::ui
