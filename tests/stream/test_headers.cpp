// Issue #16's header options over loopback: a player that acknowledges every K packets still
// acknowledges each one, keeps flow control right (a paused one holds up nobody, and owes the
// server nothing), and is slowed, not stalled, by a window smaller than K; a server that
// coalesces still sends every packet in order; bad values name the option. Every wait is bounded.

#include <doctest/doctest.h>

#include <chrono>
#include <string>
#include <vector>

#include "net_fixture.hpp"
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

namespace {

std::vector<std::string> canonicalPackets(const stream::StreamSource& source) {
    std::vector<std::string> packets;
    for (const stream::SourceFrame& frame : source.frames)
        packets.push_back(facs::formatPacket(facs::parseExpression(frame.packet)));
    return packets;
}

stream::PlayerSettings ackingEvery(std::uint16_t port, int every) {
    stream::PlayerSettings settings = playerSettings(port);
    settings.ack_every = every;
    settings.ack_delay_seconds = 0.05;
    return settings;
}

}  // namespace

TEST_CASE("ack every K: every packet acknowledged, the stream whole, in or beyond the window") {
    const stream::StreamSource source =
        script(23);  // not a multiple of K: the delay sends the rest
    for (int window : {8, 4, 1}) {
        CAPTURE(window);
        ServerLog log;
        stream::ServerSettings server_settings;
        server_settings.window = window;
        auto server = startServer(source, log, server_settings);
        ManualClock clock;
        Player player(ackingEvery(server->port(), 4), testResources(), clock);
        player.start();
        CHECK(playToEnd(player, clock, 1ms) == canonicalPackets(source));
        const PlayerSnapshot snapshot = player.snapshot();
        CHECK(snapshot.connection == ConnectionState::Ended);
        CHECK(snapshot.counters.acks_sent == source.frames.size());
        const auto status = clientStatus(*server, 1);
        REQUIRE(status);
        CHECK(status->packets_sent == source.frames.size());
        CHECK(status->packets_acknowledged == source.frames.size());
        CHECK(status->errors == 0);
    }
}

TEST_CASE("ack every K: a paused player owes nothing and holds up nobody") {
    ServerLog log;
    const stream::StreamSource source = script(40);
    stream::ServerSettings server_settings;
    server_settings.window = 8;
    auto server = startServer(source, log, server_settings);

    ManualClock slow_clock;
    stream::PlayerSettings slow_settings = ackingEvery(server->port(), 4);
    slow_settings.speed_ms = 1000;
    slow_settings.buffer_size = 6;
    slow_settings.player_buffer_size = 2;
    Player slow(slow_settings, testResources(), slow_clock);  // never updated: never drains
    slow.start();
    REQUIRE(waitUntil(slow, [](const PlayerSnapshot& s) { return s.paused_by_flow_control; }));

    ManualClock fast_clock;
    Player fast(ackingEvery(server->port(), 4), testResources(), fast_clock);
    fast.start();
    CHECK(playToEnd(fast, fast_clock, 1ms) == canonicalPackets(source));
    CHECK(fast.snapshot().connection == ConnectionState::Ended);

    // The pause went out after the acknowledgements held before it, and those held after it left
    // within the delay: the server sees every packet the paused player took acknowledged.
    CHECK(eventually([&] {
        const auto status = clientStatus(*server, 1);
        return status && status->state == stream::ClientState::Paused &&
               status->packets_acknowledged == slow.snapshot().counters.packets_received;
    }));
    CHECK(slow.snapshot().connection == ConnectionState::Streaming);
}

TEST_CASE("a server that coalesces sends every packet, in order, to players and to nc") {
    const stream::StreamSource source = script(12);
    ServerLog log;
    stream::ServerSettings server_settings;
    server_settings.window = 4;
    server_settings.coalesce_seconds = 0.01;
    auto server = startServer(source, log, server_settings);
    ManualClock clock;
    Player player(ackingEvery(server->port(), 2), testResources(), clock);
    player.start();
    CHECK(playToEnd(player, clock, 1ms) == canonicalPackets(source));
    CHECK(player.snapshot().connection == ConnectionState::Ended);
    auto peer = RawPeer::connect(server->port());  // stop and wait, like nc with a human
    for (const stream::SourceFrame& frame : source.frames) {
        CHECK(peer->readPacket() == frame.packet);
        REQUIRE(peer->send("{1}"));
    }
    CHECK(peer->readToEnd() == "{-2}");
}

TEST_CASE("bad header options name the option and the range") {
    stream::PlayerSettings player;
    player.ack_every = 0;
    player.ack_delay_seconds = 2.0;
    const std::vector<stream::SettingsProblem> problems = stream::validate(player);
    REQUIRE(problems.size() == 2);
    CHECK(problems[0].field == stream::PlayerField::AckEvery);
    CHECK(problems[0].message == "0 packets is outside 1..64");
    CHECK(problems[1].field == stream::PlayerField::AckDelay);
    CHECK(problems[1].message == "2 s is outside (0, 1] s");
    stream::ServerSettings server;
    server.coalesce_seconds = -0.5;
    const std::vector<stream::ServerProblem> server_problems = stream::validate(server);
    REQUIRE(server_problems.size() == 1);
    CHECK(server_problems[0].field == stream::ServerField::Coalesce);
    CHECK(server_problems[0].message ==
          "-0.5 is outside 0..1 seconds (0 writes each packet at once)");
}
