#include "ui/stream_session.hpp"

#include "stream/source.hpp"
#include "ui/suite_state.hpp"

namespace facsimile::ui {

PausableClock::time_point PausableClock::now() const {
    auto real = std::chrono::steady_clock::now();
    return (paused_ ? paused_at_ : real) - paused_total_;
}

void PausableClock::setPaused(bool paused) {
    if (paused == paused_) return;
    auto real = std::chrono::steady_clock::now();
    if (paused) {
        paused_at_ = real;
    } else {
        paused_total_ += real - paused_at_;
    }
    paused_ = paused;
}

bool StreamSession::start(SuiteState& state) {
    stop();
    try {
        if (use_demo_server) {
            stream::ServerSettings server_settings;
            server_settings.host = "127.0.0.1";
            server_settings.port = 0;  // any free port: several suites may run at once
            server_settings.loop = demo_loop;
            demo_ = std::make_unique<stream::Server>(stream::basicExpressionsSource(state.data.expressions),
                                                     server_settings);
            demo_->start();
            settings.host = "127.0.0.1";
            settings.port = demo_->port();
        }
        stream::PlayerResources resources{state.library, state.data.rules, state.data.expressions};
        player_ = std::make_unique<stream::Player>(settings, std::move(resources), clock_);
        player_->start();
        clock_.setPaused(false);
        state.setStatus("Connecting to " + settings.host + ":" + std::to_string(settings.port) +
                        (use_demo_server ? " (the local demo server)" : ""));
        return true;
    } catch (const stream::SettingsError& e) {
        std::string message = "Cannot start:";
        for (const auto& problem : e.problems()) message += " " + problem.field + ": " + problem.message + ";";
        state.setStatus(message, true);
    } catch (const std::exception& e) {
        state.setStatus(std::string("Cannot start: ") + e.what(), true);
    }
    player_.reset();
    demo_.reset();
    return false;
}

void StreamSession::stop() {
    if (player_) {
        player_->stop();
        snapshot_ = player_->snapshot();
    }
    player_.reset();
    if (demo_) demo_->stop();
    demo_.reset();
    clock_.setPaused(false);
}

void StreamSession::togglePause() { clock_.setPaused(!clock_.paused()); }

void StreamSession::update(SuiteState& state) {
    if (!player_) return;
    const stream::PlaybackFrame& frame = player_->update();
    auto previous = snapshot_.connection;
    snapshot_ = player_->snapshot();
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
        if (auto index = state.model.rig.channelIndex(channels[i].name)) values[*index] = frame.activations[i];
    }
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

std::string StreamSession::demoAddress() const { return demo_ ? demo_->address() : std::string(); }

}  // namespace facsimile::ui
