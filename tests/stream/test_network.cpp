// The server and the player over loopback: byte-exact packets, flow control (window, pause,
// resume, stop), end of transmission, a server that dies, slow, dead and concurrent clients,
// protocol errors from either side, OpenFace pacing. Every test uses a free port (port 0), is
// bounded by kTimeout and stops by itself.

#include <doctest/doctest.h>

#include <algorithm>
#include <asio.hpp>
#include <chrono>
#include <filesystem>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "facs/blender.hpp"
#include "facs/library.hpp"
#include "net_fixture.hpp"
#include "skip.hpp"
#include "stream/clock.hpp"
#include "stream/player.hpp"
#include "stream/server.hpp"
#include "stream/source.hpp"

using namespace facsimile;
using namespace net_fixture;
using namespace std::chrono_literals;
using stream::ConnectionState;
using stream::ManualClock;
using stream::Player;
using stream::PlayerSnapshot;
using stream::Server;

namespace {

/// `count` distinct packets, so that order is visible: AU 1, 5, 12, 26 in turn, at rising
/// intensities.
stream::StreamSource numberedScript(int count) {
    std::string script;
    const int aus[] = {1, 5, 12, 26};
    for (int i = 0; i < count; ++i)
        script += std::to_string(aus[i % 4]) + ":0." + std::to_string(10 + i / 4) + "\n";
    return stream::parseScript(script, "numbered.txt", nullptr);
}

std::vector<std::string> packetsOf(const stream::StreamSource& source) {
    std::vector<std::string> packets;
    for (const stream::SourceFrame& frame : source.frames) packets.push_back(frame.packet);
    return packets;
}

std::size_t count(const std::string& text, const std::string& what) {
    std::size_t n = 0;
    for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1))
        ++n;
    return n;
}

}  // namespace

TEST_CASE("the server sends the paper's bytes, one packet per acknowledgement, then {-2}") {
    ServerLog log;
    auto server = startServer(stream::parseScript("1+2+5+15+16+20+26\n1+2+4+5+15+20+26\n"
                                                  "2+4+9+15+17\n2+4+7+9+10+20+26\n1+6+12+14\n"
                                                  "1+4+15+23\n",
                                                  "six.txt", nullptr),
                              log);
    CHECK(log.contains("listening on 127.0.0.1:" + std::to_string(server->port())));
    auto peer = RawPeer::connect(server->port());
    const std::vector<std::string> expected = {"{1,2,5,15,16,20,26}", "{1,2,4,5,15,20,26}",
                                               "{2,4,9,15,17}",       "{2,4,7,9,10,20,26}",
                                               "{1,6,12,14}",         "{1,4,15,23}"};
    for (const std::string& packet : expected) {
        CHECK(peer->readPacket() == packet);
        // Stop and wait: nothing more until the acknowledgement.
        CHECK(peer->readFor(30ms).empty());
        REQUIRE(peer->send("{1}"));
    }
    CHECK(peer->readPacket() == "{-2}");
    CHECK(peer->waitForClose());
    CHECK(log.waitFor("end of transmission after 6 packets"));
    const auto status = clientStatus(*server, 1);
    REQUIRE(status);
    CHECK(status->state == stream::ClientState::Ended);
    CHECK(status->packets_sent == 6);
    CHECK(status->packets_acknowledged == 6);
    CHECK(status->bytes_sent == 19 + 18 + 13 + 18 + 11 + 11 + 4);
}

TEST_CASE("--window K lets K packets go unacknowledged") {
    ServerLog log;
    stream::ServerSettings settings;
    settings.window = 3;
    const stream::StreamSource source = numberedScript(10);
    auto server = startServer(source, log, settings);
    auto peer = RawPeer::connect(server->port());
    std::string got;
    for (int i = 0; i < 3; ++i) got += peer->readPacket();
    CHECK(got == source.frames[0].packet + source.frames[1].packet + source.frames[2].packet);
    CHECK(peer->readFor(50ms).empty());
    REQUIRE(peer->send("{1}"));
    CHECK(peer->readPacket() == source.frames[3].packet);
    CHECK(peer->readFor(30ms).empty());
    REQUIRE(peer->send("{1}{1}"));
    CHECK(peer->readPacket() == source.frames[4].packet);
    CHECK(peer->readPacket() == source.frames[5].packet);
    CHECK(peer->readFor(30ms).empty());
    const auto status = clientStatus(*server, 1);
    REQUIRE(status);
    CHECK(status->in_flight == 3);
    CHECK(status->packets_sent == 6);
}

TEST_CASE("pause holds a client's stream until resume; stop ends that client only") {
    ServerLog log;
    const stream::StreamSource source = numberedScript(10);
    auto server = startServer(source, log);
    auto first = RawPeer::connect(server->port());
    auto second = RawPeer::connect(server->port());
    CHECK(first->readPacket() == source.frames[0].packet);
    CHECK(second->readPacket() == source.frames[0].packet);

    REQUIRE(first->send("{-1}{1}"));  // as the player does when its Receiver fills up
    CHECK(first->readFor(60ms).empty());
    CHECK(log.waitFor("paused after 1 of 10 packets"));
    CHECK(
        eventually([&] { return clientStatus(*server, 1)->state == stream::ClientState::Paused; }));
    REQUIRE(second->send("{1}"));  // the other client is not held up
    CHECK(second->readPacket() == source.frames[1].packet);

    REQUIRE(first->send(" {-3} "));
    CHECK(first->readPacket() == source.frames[1].packet);
    CHECK(log.waitFor("resumed after 1 of 10 packets"));

    REQUIRE(first->send("{-4}"));
    CHECK(first->waitForClose());
    CHECK(log.waitFor("stopped by the client after 2 of 10 packets"));
    CHECK(eventually(
        [&] { return clientStatus(*server, 1)->state == stream::ClientState::Stopped; }));
    REQUIRE(second->send("{1}"));
    CHECK(second->readPacket() == source.frames[2].packet);
}

TEST_CASE("bad input from a client is logged and ignored; the stream goes on") {
    ServerLog log;
    const stream::StreamSource source = numberedScript(5);
    auto server = startServer(source, log);
    auto peer = RawPeer::connect(server->port());
    CHECK(peer->readPacket() == source.frames[0].packet);
    REQUIRE(peer->send("hello\n{7}{-2}{1,2}{1"));
    REQUIRE(peer->send("{1}"));
    CHECK(peer->readPacket() == source.frames[1].packet);
    CHECK(log.contains("stray bytes outside any packet: 'hello'"));
    CHECK(log.contains("control code '7' is not one a client sends"));
    CHECK(log.contains("the server's, not a client's"));
    CHECK(log.contains("'{1,2}' is not a control code"));
    CHECK(log.contains("was never closed"));
    REQUIRE(peer->send("{1}{1}"));
    CHECK(peer->readPacket() == source.frames[2].packet);
    CHECK(log.contains("acknowledgement with no packet outstanding"));
    CHECK(clientStatus(*server, 1)->errors == 6);
}

TEST_CASE("--loop starts the source again instead of ending the transmission") {
    ServerLog log;
    stream::ServerSettings settings;
    settings.loop = true;
    const stream::StreamSource source = numberedScript(3);
    auto server = startServer(source, log, settings);
    auto peer = RawPeer::connect(server->port());
    for (int i = 0; i < 7; ++i) {
        CHECK(peer->readPacket() == source.frames[static_cast<std::size_t>(i % 3)].packet);
        REQUIRE(peer->send("{1}"));
    }
    CHECK(clientStatus(*server, 1)->passes == 2);
    CHECK_FALSE(log.contains("end of transmission"));
}

TEST_CASE("end to end: every packet is played once, in order, then the transmission ends") {
    ServerLog log;
    const stream::StreamSource source = numberedScript(40);
    auto server = startServer(source, log);
    ManualClock clock;
    stream::PlayerSettings settings = playerSettings(server->port(), 10);
    Player player(settings, testResources(), clock);
    player.start();
    const std::vector<std::string> reached = playToEnd(player, clock, 10ms);
    CHECK(reached == packetsOf(source));

    const PlayerSnapshot snapshot = player.snapshot();
    CHECK(snapshot.connection == ConnectionState::Ended);
    CHECK(snapshot.finished);
    CHECK(snapshot.last_error.empty());
    CHECK(snapshot.counters.packets_received == 40);
    CHECK(snapshot.counters.packets_played == 40);
    CHECK(snapshot.counters.acks_sent == 40);
    CHECK(snapshot.counters.errors == 0);
    CHECK(snapshot.counters.pauses == 0);
    CHECK(snapshot.counters.bytes_received == source.totalBytes() + 4);
    CHECK(snapshot.counters.bytes_sent == 40 * 3);
    CHECK(snapshot.player_buffer_state == 0);
    CHECK(snapshot.current_frame_state == 0);
    REQUIRE(snapshot.expressions.size() == 40);
    for (std::size_t i = 0; i < 40; ++i) {
        const stream::ExpressionStats& row = snapshot.expressions[i];
        CHECK(row.expression == source.frames[i].packet);
        CHECK(row.received == 1);
        CHECK(row.played == 1);
        CHECK(row.bytesPerPacket() == doctest::Approx(source.frames[i].packet.size()));
        CHECK(row.meanPlaybackSeconds() == doctest::Approx(0.010));
        CHECK(row.bandwidthBitsPerSecond() ==
              doctest::Approx(8.0 * source.frames[i].packet.size() / 0.010));
        // Stop and wait: each packet is received after its own acknowledgement's round trip (or
        // the connection), never before it was let go, and within the test's bounded wait.
        CHECK(row.receive_seconds > 0.0);
        CHECK(row.meanReceiveSeconds() == doctest::Approx(row.receive_seconds));
        CHECK(row.meanReceiveSeconds() < 5.0);
    }
    // The log has the packets both ways, and the final {-2}.
    CHECK(std::count_if(snapshot.log.begin(), snapshot.log.end(), [](const stream::LogEntry& e) {
              return e.direction == stream::LogDirection::Received &&
                     e.kind == stream::LogKind::Data;
          }) == 40);
    CHECK(std::any_of(snapshot.log.begin(), snapshot.log.end(),
                      [](const stream::LogEntry& e) { return e.text == "{-2}"; }));
    CHECK_FALSE(snapshot.fill_history.empty());

    const nlohmann::json json = nlohmann::json::parse(stream::statisticsJson(snapshot, settings));
    CHECK(json["session"]["packets_played"] == 40);
    CHECK(json["session"]["state"] == "ended");
    CHECK(json["settings"]["player_speed_ms"] == 10);
    CHECK(json["expressions"].size() == 40);
    CHECK(json["expressions"][0]["bytes_per_packet"] == source.frames[0].packet.size());

    CHECK(eventually([&] { return !clientStatus(*server, 1)->connected; }));
    CHECK(clientStatus(*server, 1)->state == stream::ClientState::Ended);
}

TEST_CASE("the controller interpolates linearly between key frames at Player Speed") {
    ServerLog log;
    auto server = startServer(stream::parseScript("1\n5\n", "two.txt", nullptr), log);
    ManualClock clock;
    Player player(playerSettings(server->port(), 100), testResources(), clock);
    player.start();
    REQUIRE(waitUntil(player, [](const PlayerSnapshot& s) {
        return s.connection == ConnectionState::Ended && s.receiver_fill == 1 &&
               s.playout_fill == 1;
    }));
    CHECK(player.snapshot().player_buffer_state == 1);

    stream::PlaybackFrame frame = player.update();  // starts the transition neutral -> {1}
    CHECK(frame.current_frame_state == 1);
    CHECK(frame.key_frame == "{1}");
    CHECK(frame.activations == std::vector<float>{0, 0, 0, 0});
    // Taking {1} emptied Playout: the reader refills it from the Receiver.
    REQUIRE(waitUntil(player, [](const PlayerSnapshot& s) { return s.playout_fill == 1; }));

    clock.advance(50ms);
    frame = player.update();
    CHECK(frame.progress == doctest::Approx(0.5));
    CHECK(frame.activations[0] == doctest::Approx(0.5f));  // Brow
    const PlayerSnapshot halfway = player.snapshot();
    CHECK(halfway.current_frame_state == 1);
    CHECK(halfway.interpolation_progress == doctest::Approx(0.5));
    CHECK(halfway.current_key_frame == "{1}");

    clock.advance(75ms);  // {1} is reached at 100 ms and {5} starts there, back to back
    frame = player.update();
    CHECK(frame.reached == std::vector<std::string>{"{1}"});
    CHECK(frame.key_frame == "{5}");
    CHECK(frame.progress == doctest::Approx(0.25));
    CHECK(frame.activations[0] == doctest::Approx(0.75f));  // Brow going down
    CHECK(frame.activations[1] == doctest::Approx(0.25f));  // Lid going up

    clock.advance(75ms);
    frame = player.update();
    CHECK(frame.reached == std::vector<std::string>{"{5}"});
    CHECK(frame.current_frame_state == 0);
    CHECK(player.activationsByName() ==
          std::map<std::string, float>{
              {"Brow", 0.0f}, {"Jaw", 0.0f}, {"Lid", 1.0f}, {"Smile", 0.0f}});
    // The reader publishes the emptied Receiver on its own thread, so the session reads as
    // finished at most a moment after the last key frame is reached.
    CHECK(waitUntil(player, [](const PlayerSnapshot& s) { return s.finished; }));
    const PlayerSnapshot done = player.snapshot();
    REQUIRE(done.expressions.size() == 2);
    CHECK(done.expressions[0].meanPlaybackSeconds() == doctest::Approx(0.125));  // seen at 125 ms
    CHECK(done.expressions[1].meanPlaybackSeconds() == doctest::Approx(0.100));
}

TEST_CASE("the AU Mixer and the AU Blender shape the key frames") {
    ServerLog log;
    auto server = startServer(stream::parseScript("1+2\n", "mix.txt", nullptr), log);
    auto endFrame = [&](facs::MixerKind mixer, bool rules) {
        ManualClock clock;
        stream::PlayerSettings settings = playerSettings(server->port(), 5);
        settings.mixer = mixer;
        settings.use_rules = rules;
        stream::PlayerResources resources = testResources();
        facs::Rule masking;
        masking.id = "test-1-masks-2";
        masking.kind = facs::RuleKind::Dominance;
        masking.dominant = 1;
        masking.masked = 2;
        masking.strength = 1.0f;
        masking.source = "this test";
        masking.note = "a rule the test can see: AU 1 hides AU 2 completely";
        resources.rules = facs::Blender({masking});
        Player player(settings, std::move(resources), clock);
        player.start();
        playToEnd(player, clock, 5ms);
        return std::make_pair(player.frame().activations[0], player.snapshot().current_refined);
    };
    CHECK(endFrame(facs::MixerKind::Average, false).first == doctest::Approx(0.75f));
    CHECK(endFrame(facs::MixerKind::Maximum, false).first == doctest::Approx(1.0f));
    const auto [brow, refined] = endFrame(facs::MixerKind::Average, true);
    CHECK(brow == doctest::Approx(1.0f));  // AU 2 masked away
    CHECK(refined == "1");
}

TEST_CASE("the reader pauses the server when the Receiver is full and resumes at the threshold") {
    ServerLog log;
    const stream::StreamSource source = numberedScript(30);
    auto server = startServer(source, log);
    ManualClock clock;
    stream::PlayerSettings settings = playerSettings(server->port(), 5);
    settings.buffer_size = 6;
    settings.player_buffer_size = 3;
    settings.threshold_percent = 50;
    REQUIRE(settings.resumeFill() == 3);
    Player player(settings, testResources(), clock);
    player.start();

    // Nothing plays yet: the first packet goes straight to Playout, six more fill the Receiver.
    REQUIRE(waitUntil(player, [](const PlayerSnapshot& s) { return s.paused_by_flow_control; }));
    PlayerSnapshot paused = player.snapshot();
    CHECK(paused.receiver_fill == 6);
    CHECK(paused.receiver_capacity == 6);
    CHECK(paused.playout_fill == 1);
    CHECK(paused.resume_fill == 3);
    CHECK(paused.counters.pauses == 1);
    CHECK(log.waitFor("paused after 7 of 30 packets"));
    // The pause reached the server before the acknowledgement, so nothing more was sent: the
    // server is paused with nothing in flight, and every byte it sent has arrived (the two
    // counts agree), seven packets of them.
    REQUIRE(eventually([&] {
        const auto client = clientStatus(*server, 1);
        // The last acknowledgement may still be on its way when the pause has arrived.
        return client && client->state == stream::ClientState::Paused && client->in_flight == 0 &&
               player.snapshot().counters.bytes_received == client->bytes_sent;
    }));
    CHECK(player.snapshot().counters.packets_received == 7);
    const auto status = clientStatus(*server, 1);
    CHECK(status->packets_sent == 7);
    CHECK(status->in_flight == 0);
    CHECK(status->state == stream::ClientState::Paused);

    // Play one key frame at a time, and only once the network has caught up (the reader paused,
    // or the stream ended), so that every cycle fills the Receiver again.
    std::vector<std::string> reached;
    const auto deadline = SteadyClock::now() + kTimeout;
    while (!player.finished()) {
        REQUIRE(SteadyClock::now() < deadline);
        REQUIRE(waitUntil(player, [](const PlayerSnapshot& s) {
            return s.paused_by_flow_control || s.connection != ConnectionState::Streaming;
        }));
        clock.advance(5ms);
        const stream::PlaybackFrame& frame = player.update();
        reached.insert(reached.end(), frame.reached.begin(), frame.reached.end());
        if (frame.reached.empty()) std::this_thread::sleep_for(100us);  // a refill is on its way
    }
    CHECK(reached == packetsOf(source));
    const PlayerSnapshot done = player.snapshot();
    CHECK(done.connection == ConnectionState::Ended);
    CHECK(done.counters.pauses >= 3);
    CHECK(done.counters.resumes == done.counters.pauses);
    REQUIRE(done.flow_events.size() == done.counters.pauses + done.counters.resumes);
    for (std::size_t i = 0; i < done.flow_events.size(); ++i) {
        const stream::FlowEvent& event = done.flow_events[i];
        CAPTURE(i);
        CHECK(event.pause == (i % 2 == 0));  // strictly alternating, starting with a pause
        if (event.pause)
            CHECK(event.receiver_fill == 6);  // full
        else
            CHECK(event.receiver_fill == 3);  // drained to 50 % of 6
        if (i > 0) CHECK(event.seconds >= done.flow_events[i - 1].seconds);
    }
    CHECK(log.contains("resumed after"));
}

TEST_CASE("stop mid-stream: {-4} ends the session, the buffers are dropped, the face freezes") {
    ServerLog log;
    const stream::StreamSource source = numberedScript(50);
    auto server = startServer(source, log);
    ManualClock clock;
    stream::PlayerSettings settings = playerSettings(server->port(), 100);
    settings.buffer_size = 10;
    settings.player_buffer_size = 5;
    Player player(settings, testResources(), clock);
    player.start();
    REQUIRE(waitUntil(player, [](const PlayerSnapshot& s) { return s.paused_by_flow_control; }));
    player.update();
    clock.advance(50ms);
    const std::vector<float> frozen = player.update().activations;
    CHECK(frozen[0] == doctest::Approx(0.05f));  // half-way to {1:0.1}

    player.stop();
    player.stop();  // idempotent
    const PlayerSnapshot snapshot = player.snapshot();
    CHECK(snapshot.connection == ConnectionState::Stopped);
    CHECK(snapshot.receiver_fill == 0);
    CHECK(snapshot.playout_fill == 0);
    CHECK(snapshot.counters.packets_discarded == 10);  // all received but the one playing
    CHECK(snapshot.log.back().text == "{-4}");
    CHECK(player.finished());
    clock.advance(500ms);
    CHECK(player.update().activations == frozen);

    CHECK(log.waitFor("stopped by the client after 11 of 50 packets"));
    CHECK(eventually(
        [&] { return clientStatus(*server, 1)->state == stream::ClientState::Stopped; }));
}

TEST_CASE("the server dies mid-stream: the player plays what it has and reports the disconnect") {
    ServerLog log;
    const stream::StreamSource source = numberedScript(100);
    stream::ServerSettings settings;
    settings.rate_hz = 200.0;  // slow enough to be killed half-way
    auto server = startServer(source, log, settings);
    ManualClock clock;
    Player player(playerSettings(server->port(), 1), testResources(), clock);
    player.start();
    REQUIRE(waitUntil(player,
                      [](const PlayerSnapshot& s) { return s.counters.packets_received >= 10; }));
    server->stop();
    REQUIRE(waitUntil(
        player, [](const PlayerSnapshot& s) { return s.connection == ConnectionState::Failed; }));
    const std::vector<std::string> reached = playToEnd(player, clock, 1ms);

    const PlayerSnapshot snapshot = player.snapshot();
    const std::size_t received = snapshot.counters.packets_received;
    CHECK(received < 100);
    CHECK(snapshot.counters.packets_played == received);
    const std::vector<std::string> all = packetsOf(source);
    CHECK(reached ==
          std::vector<std::string>(all.begin(), all.begin() + static_cast<long>(received)));
    // A close, or a reset if an acknowledgement was still unread when the server went.
    CHECK(snapshot.last_error.find("before the end of transmission after " +
                                   std::to_string(received) + " packets") != std::string::npos);
    CHECK(log.contains("disconnected: the server is stopping"));
}

TEST_CASE("a slow client and a dead one never hold up a fast one") {
    ServerLog log;
    const stream::StreamSource source = numberedScript(40);
    auto server = startServer(source, log);

    auto dead = RawPeer::connect(server->port());  // connects, never reads, never acknowledges
    ManualClock slow_clock;
    stream::PlayerSettings slow_settings = playerSettings(server->port(), 1000);
    slow_settings.buffer_size = 4;
    slow_settings.player_buffer_size = 2;
    Player slow(slow_settings, testResources(), slow_clock);  // never updated: never drains
    slow.start();
    REQUIRE(waitUntil(slow, [](const PlayerSnapshot& s) { return s.paused_by_flow_control; }));

    ManualClock fast_clock;
    Player fast(playerSettings(server->port(), 1), testResources(), fast_clock);
    fast.start();
    CHECK(playToEnd(fast, fast_clock, 1ms) == packetsOf(source));
    CHECK(fast.snapshot().connection == ConnectionState::Ended);

    const PlayerSnapshot stuck = slow.snapshot();
    CHECK(stuck.connection == ConnectionState::Streaming);
    CHECK(stuck.receiver_fill == 4);
    CHECK(stuck.counters.packets_received == 5);
    const auto dead_status = clientStatus(*server, 1);
    REQUIRE(dead_status);
    CHECK(dead_status->packets_sent == 1);
    CHECK(dead_status->in_flight == 1);
    CHECK(dead_status->state == stream::ClientState::Streaming);
    CHECK(clientStatus(*server, 2)->state == stream::ClientState::Paused);
}

TEST_CASE("several clients at once each get the whole stream in order") {
    ServerLog log;
    const stream::StreamSource source = numberedScript(30);
    stream::ServerSettings server_settings;
    server_settings.window = 4;
    auto server = startServer(source, log, server_settings);
    constexpr int kClients = 4;
    std::vector<std::unique_ptr<ManualClock>> clocks;
    std::vector<std::unique_ptr<Player>> players;
    for (int i = 0; i < kClients; ++i) {
        clocks.push_back(std::make_unique<ManualClock>());
        stream::PlayerSettings settings = playerSettings(server->port(), 2 + i);
        settings.buffer_size = 8 + i;
        settings.player_buffer_size = 3;
        players.push_back(std::make_unique<Player>(settings, testResources(), *clocks.back()));
        players.back()->start();
    }
    std::vector<std::vector<std::string>> reached(kClients);
    const auto deadline = SteadyClock::now() + kTimeout;
    auto allFinished = [&] {
        return std::all_of(players.begin(), players.end(),
                           [](const auto& p) { return p->finished(); });
    };
    while (!allFinished()) {
        REQUIRE(SteadyClock::now() < deadline);
        for (int i = 0; i < kClients; ++i) {
            clocks[static_cast<std::size_t>(i)]->advance(1ms);
            const auto& frame = players[static_cast<std::size_t>(i)]->update();
            auto& list = reached[static_cast<std::size_t>(i)];
            list.insert(list.end(), frame.reached.begin(), frame.reached.end());
        }
        std::this_thread::sleep_for(100us);
    }
    for (int i = 0; i < kClients; ++i) {
        CAPTURE(i);
        CHECK(reached[static_cast<std::size_t>(i)] == packetsOf(source));
        CHECK(players[static_cast<std::size_t>(i)]->snapshot().connection ==
              ConnectionState::Ended);
    }
    CHECK(server->clients().size() == kClients);
}

TEST_CASE("the player skips garbage, oversized and bad packets, acknowledging each packet") {
    RawListener listener;
    ManualClock clock;
    Player player(playerSettings(listener.port(), 1), testResources(), clock);
    player.start();
    auto server = listener.accept();
    REQUIRE(server->send("{12}"));
    CHECK(server->readPacket() == "{1}");
    std::string oversized = "{";
    for (int i = 0; i < 600; ++i) oversized += "5,";
    oversized += "5}";
    REQUIRE(server->send("junk{1,99}" + oversized + "{1,2{5}{}{-7}{-2}"));
    std::string acks;
    const auto deadline = SteadyClock::now() + kTimeout;
    while (count(acks, "{1}") < 5 && SteadyClock::now() < deadline) acks += server->readFor(5ms);
    // {1,99}, the oversized packet, the unterminated {1,2, {5} and {} are packets; junk and
    // {-7} are not.
    CHECK(count(acks, "{1}") == 5);
    CHECK(server->waitForClose());  // the player closes after {-2}

    CHECK(playToEnd(player, clock, 1ms) == std::vector<std::string>{"{12}", "{5}", "{}"});
    const PlayerSnapshot snapshot = player.snapshot();
    CHECK(snapshot.connection == ConnectionState::Ended);
    CHECK(snapshot.counters.packets_received == 3);
    CHECK(snapshot.counters.packets_rejected == 3);
    CHECK(snapshot.counters.errors == 5);
    CHECK(snapshot.counters.acks_sent == 6);
    CHECK(player.frame().activations == std::vector<float>{0, 0, 0, 0});  // {} is neutral
    auto logged = [&](const std::string& text) {
        return std::any_of(
            snapshot.log.begin(), snapshot.log.end(), [&](const stream::LogEntry& e) {
                return e.kind == stream::LogKind::Error && e.text.find(text) != std::string::npos;
            });
    };
    CHECK(logged("stray bytes outside any packet: 'junk'"));
    CHECK(logged("AU 99 is not a FACS code"));
    CHECK(logged("1024-byte limit"));
    CHECK(logged("was never closed"));
    CHECK(logged("control code '-7' is not one a server sends"));
}

TEST_CASE("a refused connection fails at once with a message naming the address") {
    std::uint16_t port = 0;
    {
        RawListener closed;  // take a free port, then let it go
        port = closed.port();
    }
    ManualClock clock;
    Player player(playerSettings(port), testResources(), clock);
    player.start();
    REQUIRE(waitUntil(
        player, [](const PlayerSnapshot& s) { return s.connection == ConnectionState::Failed; }));
    CHECK(player.snapshot().last_error.find("cannot connect to 127.0.0.1:" +
                                            std::to_string(port)) != std::string::npos);
    CHECK(player.finished());
}

TEST_CASE("player settings are validated field by field") {
    using stream::PlayerField;
    stream::PlayerSettings settings;
    CHECK(stream::validate(settings).empty());
    CHECK(settings.resumeFill() == 40);
    settings.buffer_size = 0;
    settings.player_buffer_size = 0;
    settings.speed_ms = 1001;
    settings.threshold_percent = 0;
    settings.port = 0;
    const auto problems = stream::validate(settings);
    REQUIRE(problems.size() == 5);
    CHECK(problems[0].field == PlayerField::Port);
    CHECK(problems[1].field == PlayerField::BufferSize);
    CHECK(problems[1].message == "0 packets is outside 1..10000");
    CHECK(problems[2].field == PlayerField::PlayerBufferSize);
    CHECK(problems[3].field == PlayerField::Speed);
    CHECK(problems[3].message == "1001 ms is outside 1..1000");
    CHECK(problems[4].field == PlayerField::Threshold);
    CHECK(problems[4].message == "0% is outside 1..100");

    stream::PlayerSettings bigger;
    bigger.player_buffer_size = 101;
    REQUIRE(stream::validate(bigger).size() == 1);
    const stream::SettingsProblem larger = stream::validate(bigger)[0];
    CHECK(larger.field == PlayerField::PlayerBufferSize);
    CHECK(larger.related == PlayerField::BufferSize);
    // Each front end names both fields in its own terms.
    CHECK(larger.describe([](PlayerField field) {
        return field == PlayerField::BufferSize ? "--buffer" : "--player-buffer";
    }) == "--player-buffer 101 is larger than --buffer 100");
    CHECK(larger.describe(stream::playerFieldName) ==
          "player buffer size 101 is larger than buffer size 100");

    stream::PlayerSettings unknown;
    unknown.scheme = "nats";
    REQUIRE(stream::validate(unknown).size() == 1);
    CHECK(stream::validate(unknown)[0].field == PlayerField::Scheme);
    CHECK(stream::validate(unknown)[0].message == "'nats' is not a known source (known: tcp)");

    ManualClock clock;
    stream::PlayerSettings with_rules;  // rules on, but none given
    CHECK_THROWS_WITH_AS(static_cast<void>(Player(with_rules, testResources(), clock)),
                         doctest::Contains("rules are enabled but none were loaded"),
                         stream::SettingsError);
    CHECK_THROWS_AS(static_cast<void>(Player(bigger, testResources(), clock)),
                    stream::SettingsError);
}

TEST_CASE("server settings are validated") {
    stream::ServerSettings settings;
    CHECK(stream::validate(settings).empty());
    settings.window = 0;
    settings.rate_hz = -1.0;
    settings.port = 70000;
    const auto problems = stream::validate(settings);
    REQUIRE(problems.size() == 3);
    CHECK(problems[0].field == stream::ServerField::Port);
    CHECK(problems[1].field == stream::ServerField::Window);
    CHECK(problems[1].message == "0 is outside 1..1000");
    CHECK(problems[2].field == stream::ServerField::Rate);
    try {
        Server refused(numberedScript(1), settings);
        FAIL("the server accepted invalid settings");
    } catch (const stream::ServerError& error) {
        CHECK(error.problems() == problems);
        CHECK(std::string(error.what()).find("window 0 is outside 1..1000") != std::string::npos);
    }
    ServerLog log;
    auto first = startServer(numberedScript(1), log);
    stream::ServerSettings taken;
    taken.port = first->port();
    Server second(numberedScript(1), taken);
    const std::string expected = "cannot listen on 127.0.0.1:" + std::to_string(first->port());
    CHECK_THROWS_WITH_AS(second.start(), doctest::Contains(expected.c_str()), stream::ServerError);
}

TEST_CASE("an OpenFace source is paced by its timestamps, or by --rate") {
    const std::string csv =
        "frame, timestamp, success, AU12_r\n1, 0.00, 1, 5\n2, 0.10, 1, 4\n3, 0.20, 0, 3\n4, 0.30, "
        "1, 2\n";
    std::istringstream input(csv);
    const stream::StreamSource source = stream::parseOpenFaceCsv(input, "paced.csv");
    auto arrivalSpan = [&](stream::ServerSettings settings) {
        ServerLog log;
        auto server = startServer(source, log, settings);
        auto peer = RawPeer::connect(server->port());
        std::vector<std::string> packets;
        const auto first = SteadyClock::now();
        auto last = first;
        for (int i = 0; i < 4; ++i) {
            packets.push_back(peer->readPacket());
            last = SteadyClock::now();
            REQUIRE(peer->send("{1}"));
        }
        CHECK(packets == std::vector<std::string>{"{12}", "{12D}", "{}", "{12B}"});
        CHECK(peer->readPacket() == "{-2}");
        return std::chrono::duration<double>(last - first).count();
    };
    CHECK(arrivalSpan({}) >= 0.28);  // three intervals of 0.1 s
    stream::ServerSettings rated;
    rated.rate_hz = 4.0;
    CHECK(arrivalSpan(rated) >= 0.73);  // three intervals of 0.25 s
}

TEST_CASE("the real OpenFace clip streams end to end") {
    const std::filesystem::path fixture = std::filesystem::path(FACSIMILE_TEST_SHARED_DIR) /
                                          "fixtures" / "openface" / "facsvatar-demo-raw.csv";
    if (!std::filesystem::exists(fixture)) {
        facsimile::test::skip("the OpenFace fixture is not at " + fixture.string());
        return;
    }
    const stream::StreamSource source = stream::loadSource(fixture, nullptr);
    ServerLog log;
    stream::ServerSettings settings;
    settings.rate_hz = 5000.0;  // the clip's own 25 fps would take 20 s
    auto server = startServer(source, log, settings);
    ManualClock clock;
    Player player(playerSettings(server->port(), 1), testResources(), clock);
    player.start();
    CHECK(playToEnd(player, clock, 1ms) == packetsOf(source));
    const PlayerSnapshot snapshot = player.snapshot();
    CHECK(snapshot.connection == ConnectionState::Ended);
    CHECK(snapshot.counters.packets_played == 490);
    CHECK(snapshot.counters.errors == 0);
    // Ever-different packets share the overflow row once the table is full.
    CHECK(snapshot.expressions.size() <= stream::StatisticsTable::kMaxRows + 1);
    // Most of the clip's 17 AUs and its 10 head and eye AUs are not in the test library: each is
    // reported once, not per packet.
    CHECK(std::count_if(snapshot.log.begin(), snapshot.log.end(), [](const stream::LogEntry& e) {
              return e.text.find("not in the AU library") != std::string::npos;
          }) <= 27);
}

TEST_CASE("refresh copies only what changed, and ends equal to a full snapshot") {
    ServerLog log;
    const stream::StreamSource source = numberedScript(30);
    auto server = startServer(source, log);
    ManualClock clock;
    Player player(playerSettings(server->port(), 5), testResources(), clock);
    PlayerSnapshot kept;
    player.refresh(kept);  // before start: the settings, no log yet
    CHECK(kept.receiver_capacity == 100);
    CHECK(kept.log.empty());
    player.start();
    REQUIRE(waitUntil(player, [](const PlayerSnapshot& s) { return s.counters.acks_sent >= 5; }));
    player.refresh(kept);
    const std::size_t lines_then = kept.log.size();
    const std::string first_line = kept.log.front().text;
    CHECK(lines_then > 0);
    playToEnd(player, clock);
    REQUIRE(waitUntil(player, [](const PlayerSnapshot& s) { return s.finished; }));
    player.refresh(kept);
    // The session has ended, so no thread changes it any more: a second refresh copies nothing
    // (same version, same lines). Mid-stream the reader may bump the version at any moment.
    const std::uint64_t version = kept.version;
    const std::size_t lines_at_end = kept.log.size();
    player.refresh(kept);
    CHECK(kept.version == version);
    CHECK(kept.log.size() == lines_at_end);
    const PlayerSnapshot full = player.snapshot();
    CHECK(kept.version == full.version);
    CHECK(kept.log.front().text == first_line);  // older lines kept, newer appended
    REQUIRE(kept.log.size() == full.log.size());
    for (std::size_t i = 0; i < full.log.size(); ++i) CHECK(kept.log[i].text == full.log[i].text);
    REQUIRE(kept.fill_history.size() == full.fill_history.size());
    for (std::size_t i = 0; i < full.fill_history.size(); ++i) {
        CHECK(kept.fill_history[i].receiver_fill == full.fill_history[i].receiver_fill);
        CHECK(kept.fill_history[i].playout_fill == full.fill_history[i].playout_fill);
    }
    CHECK(kept.expressions.size() == full.expressions.size());
    CHECK(kept.counters.packets_played == 30);
    CHECK(kept.finished);
    // A copy of another session is started again, not mixed.
    Player other(playerSettings(server->port(), 5), testResources(), clock);
    other.refresh(kept);
    CHECK(kept.log.empty());
    CHECK(kept.counters.packets_played == 0);
}
