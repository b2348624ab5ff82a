// The Network panel and the suite's stream session in a headless ImGui context, over loopback:
// the stream mode offered from the panel, RECONNECT after the server is restarted, and a stream
// on NATS (a nats-server the test starts) played from the panel's nats source.

#include <doctest/doctest.h>

#include <asio.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "../stream/nats_cluster.hpp"
#include "face/face_model.hpp"
#include "shipped_face.hpp"
#include "skip.hpp"
#include "stream/livelink.hpp"
#include "stream/mediapipe.hpp"
#include "stream/nats_publisher.hpp"
#include "stream/server.hpp"
#include "stream/source.hpp"
#include "ui/imgui_harness.hpp"
#include "ui/panel_network.hpp"
#include "ui/stream_session.hpp"
#include "ui/suite_state.hpp"

using namespace facsimile;
using facsimile::test::shippedFace;
using stream::ConnectionState;

namespace {

/// Updates the session (as the suite does each frame) until `done` holds or 10 s pass.
bool updateUntil(ui::StreamSession& session, ui::SuiteState& state,
                 const std::function<bool(const stream::PlayerSnapshot&)>& done) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < until) {
        session.update(state);
        if (done(session.snapshot())) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
}

std::unique_ptr<stream::Server> serve(const char* script_text, std::uint16_t port, bool loop) {
    stream::ServerSettings settings;
    settings.host = "127.0.0.1";
    settings.port = port;
    settings.loop = loop;
    settings.rate_hz = 200.0;
    auto server = std::make_unique<stream::Server>(
        stream::parseScript(script_text, "test script", nullptr), settings);
    server->start();
    return server;
}

}  // namespace

TEST_CASE("RECONNECT on the Network panel continues the face after the server restarts") {
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    auto server = serve("12\n26\n1+2\n", 0, true);
    const std::uint16_t port = server->port();

    ui::StreamSession session;
    session.use_demo_server = false;
    session.settings.host = "127.0.0.1";
    session.settings.port = port;
    session.settings.speed_ms = 1;
    ui::NetworkPanel panel(session);
    test::ImGuiHarness harness(ImVec2(1100, 700));
    auto draw = [&] { panel.draw(state); };

    REQUIRE(session.start(state));
    REQUIRE(updateUntil(session, state, [](const stream::PlayerSnapshot& s) {
        return s.counters.packets_played >= 3;
    }));
    CHECK_FALSE(session.canReconnect());  // a healthy session has nothing to reconnect

    server->stop();  // the whole server goes away mid-stream
    REQUIRE(updateUntil(session, state, [](const stream::PlayerSnapshot& s) {
        return s.connection == ConnectionState::Failed;
    }));
    CHECK(state.status_is_error);
    CHECK(state.status.find("Connection failed") != std::string::npos);
    REQUIRE(session.canReconnect());
    const auto face_before = state.activations;

    server = serve("25\n", port, false);  // restarted on the same port, a stream that ends
    const auto button = harness.locate("RECONNECT", draw);
    REQUIRE(button);
    harness.click(*button, draw);
    CHECK(state.status == "Reconnecting to 127.0.0.1:" + std::to_string(port) + " (session 2)");
    CHECK(session.snapshot().session == 2);
    CHECK(state.activations == face_before);  // nothing jumps: the new session starts here
    REQUIRE(updateUntil(session, state, [](const stream::PlayerSnapshot& s) {
        return s.connection == ConnectionState::Ended && s.finished;
    }));
    const auto& log = session.snapshot().log;
    REQUIRE_FALSE(log.empty());
    CHECK(log.front().text.find("reconnecting to 127.0.0.1:" + std::to_string(port) +
                                " (session 2)") != std::string::npos);
    CHECK(session.snapshot().counters.packets_played == 1);
    CHECK_FALSE(session.canReconnect());
    session.stop();
}

TEST_CASE("the stream mode chosen on the panel is offered, and the demo server grants it") {
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    for (const auto mode : {stream::StreamMode::Changes, stream::StreamMode::Keyframes,
                            stream::StreamMode::Live}) {
        CAPTURE(stream::streamModeName(mode));
        ui::StreamSession session;
        session.encoding.mode = mode;
        session.settings.speed_ms = 20;  // the demo's untimed script is paced at 50 packets/s
        REQUIRE(session.start(state));
        REQUIRE(updateUntil(session, state, [](const stream::PlayerSnapshot& s) {
            return s.counters.packets_played >= 2;
        }));
        CHECK(session.snapshot().stream_mode == stream::streamModeName(mode));
        CHECK(session.snapshot().counters.errors == 0);
        session.stop();
    }
    // The paper's protocol offers nothing and gets paper packets.
    ui::StreamSession paper;
    REQUIRE(paper.start(state));
    REQUIRE(updateUntil(paper, state, [](const stream::PlayerSnapshot& s) {
        return s.counters.packets_received >= 2;
    }));
    CHECK(paper.snapshot().stream_mode.empty());
    paper.stop();
}

TEST_CASE("a demo source that cannot be served is reported, and nothing starts") {
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    ui::StreamSession session;
    session.demo_source = "no-such-clip.csv";
    CHECK_FALSE(session.start(state));
    CHECK_FALSE(session.active());
    CHECK(state.status_is_error);
    CHECK(state.status.find("no-such-clip.csv") != std::string::npos);
}

TEST_CASE("the session keeps the remote address the user typed while the demo server runs") {
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    ui::StreamSession session;
    ui::NetworkPreferences saved;
    saved.host = "10.0.0.2";
    saved.port = 4242;
    saved.stream_mode = "keyframes";
    saved.tolerance = 0.2;
    saved.speed_ms = 20;
    session.applyPreferences(saved);
    CHECK(session.encoding.mode == stream::StreamMode::Keyframes);
    CHECK(session.preferences() == saved);

    REQUIRE(session.start(state));  // the player connects to the demo server (the default)
    REQUIRE(updateUntil(session, state, [](const stream::PlayerSnapshot& s) {
        return s.connection == ConnectionState::Streaming;
    }));
    CHECK(session.snapshot().server == session.demoAddress());
    CHECK(session.snapshot().server != "10.0.0.2:4242");
    CHECK(session.settings.host == "10.0.0.2");  // the fields stay as the user typed them
    CHECK(session.settings.port == 4242);
    CHECK(session.preferences().port == 4242);
    CHECK(session.preferences().host == "10.0.0.2");
    session.stop();
    CHECK(session.settings.host == "10.0.0.2");
    CHECK(session.settings.port == 4242);
    CHECK(session.preferences() == saved);
}

TEST_CASE("the received bit rate is measured over the last five seconds") {
    ui::RateWindow rate(5.0);
    CHECK(rate.bitsPerSecond() == 0.0);
    rate.add(100.0, 0);
    CHECK(rate.bitsPerSecond() == 0.0);  // one sample: no rate yet
    for (int second = 1; second <= 10; ++second) rate.add(100.0 + second, 125u * second);
    CHECK(rate.bitsPerSecond() == doctest::Approx(1000.0));  // 125 bytes a second
    // A burst in the last second shows within the window, and ages out of it.
    rate.add(111.0, 1250 + 1000);
    CHECK(rate.bitsPerSecond() == doctest::Approx((2250.0 - 125.0 * 6) * 8 / 5));
    for (int second = 12; second <= 17; ++second) rate.add(100.0 + second, 2250);
    CHECK(rate.bitsPerSecond() == 0.0);
    // A new session's counter starts again from 0.
    rate.add(118.0, 0);
    rate.add(119.0, 50);
    CHECK(rate.bitsPerSecond() == doctest::Approx(400.0));
}

TEST_CASE("paused playback: the network runs on and the log's times keep running") {
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    auto server = serve("12\n26\n1+2\n", 0, true);
    ui::StreamSession session;
    session.use_demo_server = false;
    session.settings.port = server->port();
    session.settings.speed_ms = 1;
    session.settings.buffer_size = 20;
    session.settings.player_buffer_size = 5;
    REQUIRE(session.start(state));
    REQUIRE(updateUntil(session, state, [](const stream::PlayerSnapshot& s) {
        return s.counters.packets_played >= 3;
    }));
    session.togglePause();  // written on this thread while the reader thread logs
    REQUIRE(session.paused());
    session.update(state);
    const double paused_at = session.snapshot().seconds;
    const std::size_t played = session.snapshot().counters.packets_played;
    // Playback holds, so the Receiver fills and the reader pauses the server: lines logged
    // after the pause carry later times than it.
    REQUIRE(updateUntil(session, state, [&](const stream::PlayerSnapshot& s) {
        return s.paused_by_flow_control && !s.log.empty() && s.log.back().seconds > paused_at;
    }));
    CHECK(session.snapshot().seconds > paused_at);
    CHECK(session.snapshot().counters.packets_played <= played + 1);  // at most the one in flight
    session.togglePause();
    REQUIRE(updateUntil(session, state, [&](const stream::PlayerSnapshot& s) {
        return s.counters.packets_played > played + 1;
    }));
    session.stop();
}

TEST_CASE("STOP, START and RECONNECT retire the player without waiting for its thread") {
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    ui::StreamSession session;
    session.settings.speed_ms = 20;
    REQUIRE(session.start(state));
    REQUIRE(updateUntil(session, state, [](const stream::PlayerSnapshot& s) {
        return s.counters.packets_received >= 1;
    }));
    session.stop();
    CHECK_FALSE(session.active());
    CHECK(session.retiring() <= 1);  // handed over, reaped once its thread has ended
    // The stopped session's last words still reach the panel, and the retired one is reaped.
    const auto reaped = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (session.retiring() > 0 && std::chrono::steady_clock::now() < reaped) {
        session.update(state);
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    CHECK(session.retiring() == 0);
    CHECK(session.snapshot().connection == ConnectionState::Stopped);
    CHECK(session.snapshot().log.back().text == "{-4}");
    // START while a session runs retires the running one.
    REQUIRE(session.start(state));
    REQUIRE(session.start(state));
    CHECK(session.active());
    REQUIRE(updateUntil(session, state, [](const stream::PlayerSnapshot& s) {
        return s.connection == ConnectionState::Streaming;
    }));
    session.stop();
}

TEST_CASE("a stream on NATS plays from the Network panel: the nats source and its subject") {
    std::string why;
    const std::optional<std::string> program = nats_fixture::natsServerProgram(why);
    if (!program) {
        facsimile::test::skip(why);
        return;
    }
    nats_fixture::Cluster cluster(*program, 1);
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    ui::StreamSession session;
    session.use_demo_server = false;
    session.settings.scheme = "nats";  // as the Source combo sets it
    session.settings.host = "127.0.0.1";
    session.settings.port = cluster.clientPort(0);
    session.settings.speed_ms = 1;
    ui::NetworkPanel panel(session);
    test::ImGuiHarness harness(ImVec2(1100, 700));
    auto draw = [&] { panel.draw(state); };

    // The subject is typed into the field the nats source shows.
    const auto subject = harness.locate("Subject", draw);
    REQUIRE(subject);
    harness.click(*subject, draw);
    ImGui::GetIO().AddInputCharactersUTF8("face.panel");
    harness.frame(draw);
    harness.frame(draw);
    CHECK(session.settings.subject == "face.panel");
    const auto start = harness.locate("START", draw);
    REQUIRE(start);
    harness.click(*start, draw);
    REQUIRE(session.active());
    REQUIRE(updateUntil(session, state, [](const stream::PlayerSnapshot& s) {
        return s.connection == ConnectionState::Streaming;
    }));

    stream::NatsPublisherSettings publishing;
    publishing.rate_hz = 100.0;
    stream::NatsPublisher publisher(
        std::make_shared<stream::RecordedSource>(
            stream::parseScript("12\n26\n1+2\n5\n", "test script", nullptr)),
        stream::parseNatsAddress("nats://" + cluster.server(0) + "/face.panel"), publishing);
    publisher.start();
    REQUIRE(updateUntil(session, state, [](const stream::PlayerSnapshot& s) {
        return s.connection == ConnectionState::Ended && s.finished;
    }));
    CHECK(session.snapshot().counters.packets_received == 4);
    CHECK(session.snapshot().counters.packets_played == 4);
    CHECK(session.snapshot().stream_mode == "nats");
    session.stop();
}

TEST_CASE("the demo server streams a live Live Link phone, and a MediaPipe recording") {
    ui::SuiteState state(shippedFace(), facs::ShippedData::load());
    // A free UDP port for the demo's Live Link receiver.
    asio::io_context io;
    std::uint16_t port = 0;
    {
        asio::ip::udp::socket probe(
            io, asio::ip::udp::endpoint(asio::ip::make_address("127.0.0.1"), 0));
        port = probe.local_endpoint().port();
    }
    ui::StreamSession session;
    session.settings.speed_ms = 1;
    session.demo_source = "livelink://127.0.0.1:" + std::to_string(port);
    REQUIRE(session.start(state));
    asio::ip::udp::socket phone(io, asio::ip::udp::endpoint(asio::ip::udp::v4(), 0));
    stream::LiveLinkFrame frame;
    frame.device_id = "test phone";
    frame.curves[23] = 0.9f;  // mouthSmileLeft
    frame.curves[24] = 0.9f;  // mouthSmileRight
    const std::vector<std::uint8_t> datagram = stream::encodeLiveLink(frame);
    // The player connects to the demo server some time after start: the phone keeps sending.
    REQUIRE(updateUntil(session, state, [&](const stream::PlayerSnapshot& s) {
        phone.send_to(asio::buffer(datagram),
                      asio::ip::udp::endpoint(asio::ip::make_address("127.0.0.1"), port));
        return s.counters.packets_played >= 1;
    }));
    CHECK(session.snapshot().counters.errors == 0);
    session.stop();

    // A recording of MediaPipe blendshape lines, timed by its timestamps.
    const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                       ("facsimile-ui-test-" + std::to_string(port) + ".jsonl");
    {
        std::ofstream file(path);
        for (int i = 0; i < 3; ++i) {
            file << "{\"timestamp_ms\": " << 40 * i << ", \"face_blendshapes\": [[";
            for (std::size_t c = 0; c < stream::mediaPipeBlendshapeNames().size(); ++c)
                file << (c ? "," : "") << "{\"category_name\": \""
                     << stream::mediaPipeBlendshapeNames()[c]
                     << "\", \"score\": " << (c == 25 ? 0.2 * (i + 1) : 0.0) << "}";
            file << "]]}\n";
        }
    }
    ui::StreamSession recorded;
    recorded.settings.speed_ms = 1;
    recorded.demo_loop = false;
    recorded.demo_source = path.string();
    REQUIRE(recorded.start(state));
    REQUIRE(updateUntil(recorded, state, [](const stream::PlayerSnapshot& s) {
        return s.connection == ConnectionState::Ended && s.finished;
    }));
    CHECK(recorded.snapshot().counters.packets_played == 3);
    recorded.stop();
    std::filesystem::remove(path);

    // Standard input is for `serve -`, not for the suite.
    ui::StreamSession stdin_session;
    stdin_session.demo_source = "-";
    CHECK_FALSE(stdin_session.start(state));
    CHECK(state.status.find("does not read standard input") != std::string::npos);
}
