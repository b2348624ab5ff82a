// Fault tests over loopback (docs/reliability.md): peers that die mid-packet in either direction,
// half-open connections on both sides, silent and byte-a-second clients, floods of garbage,
// packets of 1 MiB, more clients than the server allows, and a server restarted under a playing
// player. Each test is bounded (net_fixture::kTimeout at most) and stops by itself; the server
// and the player must come through each one unharmed, and say what happened.

#include <doctest/doctest.h>

#include <chrono>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "net_fixture.hpp"
#include "stream/clock.hpp"
#include "stream/player.hpp"
#include "stream/server.hpp"

using namespace facsimile;
using namespace net_fixture;
using stream::ConnectionState;
using stream::ManualClock;
using stream::Player;
using stream::PlayerSnapshot;

namespace {

/// A normal player that plays `server`'s stream to the end; true when it ended normally having
/// played `packets` key frames.
bool playsWholeStream(std::uint16_t port, std::size_t packets) {
    ManualClock clock;
    Player player(playerSettings(port), testResources(), clock);
    player.start();
    const std::size_t reached = playToEnd(player, clock);
    const PlayerSnapshot snapshot = player.snapshot();
    return snapshot.connection == ConnectionState::Ended && reached == packets &&
           snapshot.counters.errors == 0;
}

std::string garbage(std::size_t bytes, unsigned seed) {
    std::mt19937 random(seed);
    std::string text(bytes, '\0');
    for (char& c : text) c = static_cast<char>(random() & 0xff);
    return text;
}

}  // namespace

// ---- a peer that dies mid-packet ---------------------------------------------------------------

TEST_CASE(
    "fault: the server dies mid-packet; the player plays what came and says where it stopped") {
    for (const bool reset : {false, true}) {
        CAPTURE(reset);
        RawListener listener;
        ManualClock clock;
        Player player(playerSettings(listener.port()), testResources(), clock);
        player.start();
        auto server = listener.accept();
        REQUIRE(server->send("{1}{12"));
        REQUIRE(server->readPacket() == "{1}");  // the acknowledgement of {1}
        if (reset)
            server->reset();
        else
            server->close();
        REQUIRE(waitUntil(player, [](const PlayerSnapshot& s) {
            return s.connection == ConnectionState::Failed;
        }));
        CHECK(playToEnd(player, clock) == 1);  // {1} is played, the half packet is not
        const PlayerSnapshot snapshot = player.snapshot();
        CHECK(snapshot.counters.packets_played == 1);
        if (reset) {
            CHECK(snapshot.last_error.find("before the end of transmission after 1 packet") !=
                  std::string::npos);
        } else {
            CHECK(logged(snapshot, "the stream ended inside packet '{12'"));
            CHECK(snapshot.last_error ==
                  "the server closed the connection before the end of transmission after 1 "
                  "packet");
        }
    }
}

TEST_CASE("fault: a client dies mid-packet, the server logs it and the other clients go on") {
    ServerLog log;
    auto server = startServer(script(8), log);
    for (const bool reset : {false, true}) {
        CAPTURE(reset);
        auto client = RawPeer::connect(server->port());
        REQUIRE(client->readPacket() == "{1}");
        REQUIRE(client->send("{1}{-"));  // an acknowledgement, then half a pause
        REQUIRE(client->readPacket() == "{5}");
        if (reset)
            client->reset();
        else
            client->close();
    }
    REQUIRE(log.waitFor("the stream ended inside packet '{-'; ignored"));
    CHECK(log.waitFor("disconnected after 2 of 8 packets"));
    REQUIRE(eventually([&] {
        return clientStatus(*server, 1) && !clientStatus(*server, 1)->connected &&
               clientStatus(*server, 2) && !clientStatus(*server, 2)->connected;
    }));
    CHECK(playsWholeStream(server->port(), 8));
    CHECK(server->running());
}

// ---- half-open connections ---------------------------------------------------------------------

TEST_CASE(
    "fault: a server that goes silent without closing is given up after the silence timeout") {
    RawListener listener;
    ManualClock clock;
    stream::PlayerSettings settings = playerSettings(listener.port());
    settings.silence_timeout_seconds = 0.5;
    Player player(settings, testResources(), clock);
    player.start();
    auto server = listener.accept();
    REQUIRE(server->send("{1}"));
    REQUIRE(server->readPacket() == "{1}");
    // The server keeps the connection open and never says another word (a hung process, or a
    // host that vanished: its kernel would not even answer).
    REQUIRE(waitUntil(
        player, [](const PlayerSnapshot& s) { return s.connection == ConnectionState::Failed; }));
    const PlayerSnapshot snapshot = player.snapshot();
    // Measured on the player's own clock: from the last byte it heard (the packet, logged as it
    // arrived) to the failure it logged.
    auto entry = [&](std::string_view text) {
        return std::find_if(snapshot.log.begin(), snapshot.log.end(),
                            [&](const stream::LogEntry& e) { return e.text == text; });
    };
    const auto heard = entry("{1}");
    const auto failed = entry(snapshot.last_error);
    REQUIRE(heard != snapshot.log.end());
    REQUIRE(failed != snapshot.log.end());
    CHECK(heard->direction == stream::LogDirection::Received);
    const double waited = failed->seconds - heard->seconds;
    CHECK(waited >= 0.45);
    CHECK(waited < 5.0);
    CHECK(snapshot.silence_timeout_seconds == 0.5);
    CHECK(snapshot.seconds_since_heard >= 0.45);
    CHECK(snapshot.last_error ==
          "no data from the server for 0.5 s (the silence timeout) while waiting for the stream "
          "after 1 packet; the connection is taken for dead");
    CHECK(logged(snapshot, "silence timeout"));
    CHECK(playToEnd(player, clock) == 1);  // what arrived is still played
    bool closed = false;
    server->readUntilClose(closed);
    CHECK(closed);  // the player closed its side
}

TEST_CASE("fault: a player paused by flow control is not taken for a dead connection") {
    ServerLog log;
    auto server = startServer(script(12), log);
    ManualClock clock;  // never advanced until the end: nothing plays, the Receiver fills
    stream::PlayerSettings settings = playerSettings(server->port());
    settings.buffer_size = 3;
    settings.player_buffer_size = 1;
    settings.silence_timeout_seconds = 0.3;
    Player player(settings, testResources(), clock);
    player.start();
    REQUIRE(waitUntil(player, [](const PlayerSnapshot& s) { return s.paused_by_flow_control; }));
    // Four silence timeouts on the player's clock since it paused: the server is rightly silent.
    REQUIRE(waitUntil(player, [](const PlayerSnapshot& s) {
        return !s.flow_events.empty() && s.seconds - s.flow_events.back().seconds >= 1.2;
    }));
    const PlayerSnapshot paused = player.snapshot();
    CHECK(paused.connection == ConnectionState::Streaming);
    CHECK(paused.last_error.empty());
    CHECK(playToEnd(player, clock) == 12);
    CHECK(player.snapshot().connection == ConnectionState::Ended);
}

TEST_CASE("fault: a client that stops acknowledging is closed after the acknowledgement timeout") {
    ServerLog log;
    stream::ServerSettings settings;
    settings.ack_timeout_seconds = 0.5;
    auto server = startServer(script(8), log, settings);
    auto hung = RawPeer::connect(server->port());
    REQUIRE(hung->readPacket() == "{1}");
    // A paused client is rightly silent and is kept, however long it waits.
    auto paused = RawPeer::connect(server->port());
    REQUIRE(paused->readPacket() == "{1}");
    REQUIRE(paused->send("{-1}{1}"));
    REQUIRE(log.waitFor("no acknowledgement for 0.5 s"));
    bool closed = false;
    hung->readUntilClose(closed);
    CHECK(closed);
    CHECK(clientStatus(*server, 1)->state == stream::ClientState::Disconnected);
    std::this_thread::sleep_for(700ms);
    CHECK(clientStatus(*server, 2)->connected);
    CHECK(clientStatus(*server, 2)->state == stream::ClientState::Paused);
    CHECK(log.count("no acknowledgement") == 1);
    REQUIRE(paused->send("{-3}"));  // resumed, it gets the rest
    CHECK(paused->readPacket() == "{5}");
}

// ---- silent and slow clients -------------------------------------------------------------------

TEST_CASE("fault: a client that sends nothing holds one packet and its slot, nothing more") {
    ServerLog log;
    auto server = startServer(script(40), log);
    auto silent = RawPeer::connect(server->port());
    CHECK(playsWholeStream(server->port(), 40));
    const std::optional<stream::ClientStatus> status = clientStatus(*server, 1);
    REQUIRE(status);
    CHECK(status->connected);
    CHECK(status->packets_sent == 1);  // stop and wait: one packet queued, no more
    CHECK(status->in_flight == 1);
    CHECK(status->bytes_sent == 3);
    CHECK(silent->readFor(50ms) == "{1}");
}

TEST_CASE(
    "fault: a client sending one byte a second is served at its pace; others are not slowed") {
    ServerLog log;
    stream::ServerSettings settings;
    settings.ack_timeout_seconds = 3.5;
    auto server = startServer(script(40), log, settings);
    auto slow = RawPeer::connect(server->port());
    REQUIRE(slow->readPacket() == "{1}");
    auto garbage_dribbler = RawPeer::connect(server->port());
    REQUIRE(garbage_dribbler->readPacket() == "{1}");
    const auto started = SteadyClock::now();
    std::thread fast([&] { CHECK(playsWholeStream(server->port(), 40)); });
    // "{1}" one byte a second: a real acknowledgement, slowly; "xyz" the same pace, never one.
    const std::string acknowledgement = "{1}";
    const std::string noise = "xyz";
    for (std::size_t i = 0; i < acknowledgement.size(); ++i) {
        CHECK(slow->send(acknowledgement.substr(i, 1)));
        CHECK(garbage_dribbler->send(noise.substr(i, 1)));
        std::this_thread::sleep_for(1s);
    }
    fast.join();
    CHECK(slow->readPacket() == "{5}");
    CHECK(clientStatus(*server, 1)->packets_acknowledged == 1);  // client 1 is `slow`
    // Bytes that never acknowledge anything do not keep a client alive.
    REQUIRE(log.waitFor("no acknowledgement for 3.5 s"));
    REQUIRE(clientStatus(*server, 2));  // client 2 is `garbage_dribbler`
    CHECK_FALSE(clientStatus(*server, 2)->connected);
    CHECK(clientStatus(*server, 1)->connected);
    CHECK(std::chrono::duration<double>(SteadyClock::now() - started).count() < 10.0);
}

// ---- floods and giants -------------------------------------------------------------------------

TEST_CASE("fault: a client flooding garbage is counted, logged at a bounded rate and served") {
    ServerLog log;
    auto server = startServer(script(40), log);
    auto flood = RawPeer::connect(server->port());
    REQUIRE(flood->readPacket() == "{1}");
    const std::size_t before = log.size();
    std::thread fast([&] { CHECK(playsWholeStream(server->port(), 40)); });
    // 4 MiB of random bytes with no '{', so nothing in them is a packet.
    std::string noise = garbage(4 << 20, 7);
    for (char& c : noise)
        if (c == '{' || c == '}') c = '#';
    CHECK(flood->send(noise));
    fast.join();
    REQUIRE(eventually([&] { return clientStatus(*server, 1)->errors >= 4096; }));
    CHECK(log.count("further errors from this client are counted, not logged") == 1);
    // At most kMaxLoggedErrors error lines for the flood, however long it lasts.
    CHECK(log.size() - before < stream::ServerSettings::kMaxLoggedErrorsPerClient + 20);
    // After all that the client is still served: it acknowledges and gets the next packet.
    CHECK(flood->send("{1}"));
    CHECK(flood->readPacket() == "{5}");
}

TEST_CASE("fault: a server flooding garbage, the player skips it, keeps a bounded log and plays") {
    RawListener listener;
    ManualClock clock;
    Player player(playerSettings(listener.port()), testResources(), clock);
    player.start();
    auto server = listener.accept();
    std::string noise = garbage(2 << 20, 11);
    for (char& c : noise)
        if (c == '{' || c == '}') c = '#';
    REQUIRE(server->send(noise + "{12}"));
    CHECK(server->readPacket() == "{1}");
    REQUIRE(server->send("{-2}"));
    CHECK(playToEnd(player, clock) == 1);
    const PlayerSnapshot snapshot = player.snapshot();
    CHECK(snapshot.connection == ConnectionState::Ended);
    CHECK(snapshot.counters.errors >= 2048);
    CHECK(snapshot.log.size() <= Player::kLogCapacity);
    CHECK(snapshot.counters.bytes_received == noise.size() + 8);
}

TEST_CASE("fault: a packet of 1 MiB is skipped whole, in either direction") {
    const std::string giant = "{" + std::string(1 << 20, '1') + "}";
    SUBCASE("from the server: rejected, acknowledged, and the stream goes on") {
        RawListener listener;
        ManualClock clock;
        Player player(playerSettings(listener.port()), testResources(), clock);
        player.start();
        auto server = listener.accept();
        REQUIRE(server->send(giant));
        CHECK(server->readPacket() == "{1}");  // acknowledged, so stop and wait goes on
        REQUIRE(server->send("{5}{-2}"));
        CHECK(playToEnd(player, clock) == 1);
        const PlayerSnapshot snapshot = player.snapshot();
        CHECK(snapshot.connection == ConnectionState::Ended);
        CHECK(snapshot.counters.packets_rejected == 1);
        CHECK(logged(snapshot, "of 1048578 bytes is over the 1024-byte limit; skipped"));
    }
    SUBCASE("from a client: logged once, ignored, and its stream goes on") {
        ServerLog log;
        auto server = startServer(script(3), log);
        auto client = RawPeer::connect(server->port());
        REQUIRE(client->readPacket() == "{1}");
        REQUIRE(client->send(giant + "{1}"));
        CHECK(client->readPacket() == "{5}");
        CHECK(log.count("of 1048578 bytes is over the 1024-byte limit; skipped; ignored") == 1);
        CHECK(clientStatus(*server, 1)->errors == 1);
    }
}

TEST_CASE("fault: a server that ignores {-1} cannot overfill the Receiver, in either mode") {
    for (const bool timed : {false, true}) {
        CAPTURE(timed);
        RawListener listener;
        ManualClock clock;  // never advanced: nothing is played, so the Receiver must fill
        stream::PlayerSettings settings = playerSettings(listener.port());
        settings.buffer_size = 10;
        settings.player_buffer_size = 2;
        if (timed) settings.extensions = {stream::StreamMode::Changes};
        Player player(settings, testResources(), clock);
        player.start();
        auto server = listener.accept();
        std::string burst;
        if (timed) {
            REQUIRE(server->readPacket() == "{?changes}");
            burst = "{=changes}";
        }
        // 300 packets at once, as a server that takes no notice of flow control would send them.
        for (int i = 1; i <= 300; ++i)
            burst += timed ? "{@" + std::to_string(i) + ",12:." + std::to_string(10 + i % 80) + "}"
                           : std::string(i % 2 ? "{12}" : "{5}");
        REQUIRE(server->send(burst));
        REQUIRE(
            waitUntil(player, [](const PlayerSnapshot& s) { return s.paused_by_flow_control; }));
        std::this_thread::sleep_for(300ms);  // time to read on, if the reader wrongly did
        const PlayerSnapshot snapshot = player.snapshot();
        CHECK(snapshot.receiver_fill <= 10);
        CHECK(snapshot.playout_fill <= 2);
        CHECK(snapshot.counters.packets_received <= 12);
        player.stop();
    }
}

// ---- the connection limit ----------------------------------------------------------------------

TEST_CASE("fault: clients beyond --max-clients are refused with a line, the others are unharmed") {
    ServerLog log;
    stream::ServerSettings settings;
    settings.max_clients = 2;
    auto server = startServer(script(6), log, settings);
    auto first = RawPeer::connect(server->port());
    auto second = RawPeer::connect(server->port());
    REQUIRE(first->readPacket() == "{1}");
    REQUIRE(second->readPacket() == "{1}");

    auto third = RawPeer::connect(server->port());
    bool closed = false;
    CHECK(third->readUntilClose(closed) ==
          "server full: 2 of 2 clients connected; try again later\n");
    CHECK(closed);
    CHECK(log.waitFor("refused: 2 of 2 clients connected (--max-clients 2)"));

    // A player beyond the limit fails and says what the server said.
    ManualClock clock;
    Player refused(playerSettings(server->port()), testResources(), clock);
    refused.start();
    REQUIRE(waitUntil(
        refused, [](const PlayerSnapshot& s) { return s.connection == ConnectionState::Failed; }));
    CHECK(refused.snapshot().last_error.find(
              "the server said: 'server full: 2 of 2 clients connected; try again later'") !=
          std::string::npos);

    // The two already connected were not disturbed, and a slot freed is a slot to take.
    CHECK(first->send("{1}"));
    CHECK(first->readPacket() == "{5}");
    second->close();
    REQUIRE(eventually([&] { return !clientStatus(*server, 2)->connected; }));
    CHECK(playsWholeStream(server->port(), 6));
    CHECK(first->send("{1}"));
    CHECK(first->readPacket() == "{12}");
}

// ---- the server restarted under a playing player ------------------------------------------------

TEST_CASE("fault: the server restarts, the player plays what it has, then reconnects on request") {
    // Both logs outlive the servers that write to them (declared before `server`).
    ServerLog first_log;
    ServerLog second_log;
    stream::ServerSettings slow;
    slow.rate_hz = 200.0;
    slow.loop = true;
    auto server = startServer(script(4), first_log, slow);
    const std::uint16_t port = server->port();

    ManualClock clock;
    stream::PlayerSettings settings = playerSettings(port, 10);
    Player player(settings, testResources(), clock);
    player.start();
    REQUIRE(waitUntil(player,
                      [](const PlayerSnapshot& s) { return s.counters.packets_received >= 6; }));
    server->stop();  // the whole server goes away, mid-stream
    REQUIRE(waitUntil(
        player, [](const PlayerSnapshot& s) { return s.connection == ConnectionState::Failed; }));
    const std::size_t received = player.snapshot().counters.packets_received;
    CHECK(playToEnd(player, clock) == received);  // everything that arrived is played
    const PlayerSnapshot ended = player.snapshot();
    CHECK(ended.last_error.find("before the end of transmission") != std::string::npos);
    CHECK(ended.session == 1);
    const std::vector<float> face = player.frame().activations;

    // A new server on the same port, with a stream that ends.
    server = startServer(script(5), second_log, {}, port);
    std::unique_ptr<Player> next = player.reconnect();
    REQUIRE(next);
    CHECK(next->frame().activations == face);  // the face continues from where it stopped
    next->start();
    CHECK(playToEnd(*next, clock) == 5);
    const PlayerSnapshot again = next->snapshot();
    CHECK(again.connection == ConnectionState::Ended);
    CHECK(again.session == 2);
    CHECK(logged(again, "reconnecting to 127.0.0.1:" + std::to_string(port) +
                            " (session 2) after: " + ended.last_error));
}

// ---- settings of the new limits ----------------------------------------------------------------

TEST_CASE("fault: the limits that bound the server and the player are validated") {
    stream::ServerSettings server;
    server.max_clients = 0;
    server.ack_timeout_seconds = -1;
    server.rate_hz = 1e-300;  // one packet per 1e300 s would overflow the pacing timer
    const std::vector<stream::ServerProblem> problems = stream::validate(server);
    REQUIRE(problems.size() == 3);
    CHECK(problems[0].field == stream::ServerField::Rate);
    CHECK(problems[0].message == "1e-300 is outside [0.001, 10000] packets per second");
    CHECK(problems[1].field == stream::ServerField::MaxClients);
    CHECK(problems[1].message == "0 is outside 1..10000");
    CHECK(problems[2].field == stream::ServerField::AckTimeout);
    CHECK(problems[2].message == "-1 is outside 0..86400 seconds (0 never times out)");

    stream::PlayerSettings player;
    player.silence_timeout_seconds = -2;
    const std::vector<stream::SettingsProblem> player_problems = stream::validate(player);
    REQUIRE(player_problems.size() == 1);
    CHECK(player_problems[0].field == stream::PlayerField::SilenceTimeout);
    CHECK(player_problems[0].message == "-2 s is outside 0..3600 s (0 never times out)");
}
