// The protocol extensions over loopback: a paper-only peer (no hello) still gets the paper's
// bytes from a server in an extension mode; a hello is answered with an accept and switches the
// stream at the next packet; hellos for other modes fall back to paper packets; a player that
// offers extensions plays a paper-only server; changes, keyframes and live play end to end; a key
// frame's time, not Player Speed, times its transition. Free ports, every wait bounded by kTimeout.

#include <doctest/doctest.h>

#include <algorithm>
#include <asio.hpp>
#include <chrono>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "facs/library.hpp"
#include "net_fixture.hpp"
#include "skip.hpp"
#include "stream/clock.hpp"
#include "stream/encoding.hpp"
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
using stream::StreamMode;

namespace {

/// A player offering `extensions` in its hello (none: the paper's protocol).
stream::PlayerSettings offeringSettings(std::uint16_t port, std::vector<StreamMode> extensions,
                                        int speed_ms = 1) {
    stream::PlayerSettings settings;
    settings.port = port;
    settings.speed_ms = speed_ms;
    settings.use_rules = false;
    settings.extensions = std::move(extensions);
    return settings;
}

/// A timed source from a script, frame i at `seconds[i]`.
stream::StreamSource timedScript(const std::string& script, const std::vector<double>& seconds) {
    stream::StreamSource source = stream::parseScript(script, "timed.txt", nullptr);
    REQUIRE(source.frames.size() == seconds.size());
    source.timed = true;
    for (std::size_t i = 0; i < seconds.size(); ++i) source.frames[i].seconds = seconds[i];
    return source;
}

/// Twelve frames 20 ms apart: AU 12 rising and falling, AU 26 opening late.
stream::StreamSource risingAndFalling() {
    std::string script;
    std::vector<double> seconds;
    const float smile[] = {0.1f, 0.3f, 0.5f, 0.7f, 0.9f, 1.0f, 0.8f, 0.6f, 0.6f, 0.6f, 0.2f, 0.0f};
    for (int i = 0; i < 12; ++i) {
        script += "12:" + facs::formatNumber(smile[i]) + (i >= 8 ? "+26:0.5" : "") + "\n";
        seconds.push_back(0.02 * i);
    }
    return timedScript(script, seconds);
}

stream::ServerSettings serving(StreamMode mode, double tolerance = 0.05) {
    stream::ServerSettings settings;
    settings.encoding.mode = mode;
    settings.encoding.tolerance = tolerance;
    return settings;
}

std::string allPackets(const stream::StreamSource& source) {
    std::string bytes;
    for (const stream::SourceFrame& frame : source.frames) bytes += frame.packet;
    return bytes;
}

/// What a server in `settings.mode` sends after paper frame 0: the encoder started from it.
std::string expectedAfterFirstFrame(const stream::StreamSource& source,
                                    const stream::EncoderSettings& settings,
                                    const stream::AuTrack& track) {
    auto encoder = stream::makeEncoder(settings, track.channels);
    encoder->start(facs::parseExpression(source.frames[0].packet).units, track.seconds[0]);
    std::vector<std::string> packets;
    for (std::size_t i = 1; i < track.frameCount(); ++i)
        encoder->push(track.seconds[i], track.values[i], packets);
    encoder->finish(packets);
    std::string bytes;
    for (const std::string& packet : packets) bytes += packet;
    return bytes;
}

std::optional<stream::ClientStatus> onlyClient(const Server& server) {
    const std::vector<stream::ClientStatus> clients = server.clients();
    if (clients.size() != 1) return std::nullopt;
    return clients.front();
}

}  // namespace

TEST_CASE("a server in an extension mode sends the paper's bytes to a peer without a hello") {
    const stream::StreamSource source = risingAndFalling();
    for (StreamMode mode : {StreamMode::Changes, StreamMode::Keyframes, StreamMode::Live}) {
        ServerLog log;
        auto server = startServer(source, log, serving(mode));
        auto peer = RawPeer::connect(server->port());
        CHECK(peer->readToEnd() == allPackets(source) + "{-2}");
        const auto status = onlyClient(*server);
        REQUIRE(status);
        CHECK(status->mode == StreamMode::Full);
        CHECK(status->errors == 0);
    }
}

TEST_CASE("a hello that offers the server's mode gets an accept, then timed frames") {
    const stream::StreamSource source = risingAndFalling();
    const stream::AuTrack track = stream::trackOf(source, stream::frameTimes(source, std::nullopt));
    for (StreamMode mode : {StreamMode::Changes, StreamMode::Keyframes, StreamMode::Live}) {
        CAPTURE(stream::streamModeName(mode));
        const stream::ServerSettings settings = serving(mode);
        ServerLog log;
        auto server = startServer(source, log, settings);
        auto peer = RawPeer::connect(server->port());
        REQUIRE(peer->send("{?changes,keyframes,live}"));
        // Frame 0 left on connection, before the hello arrived: the paper's packet. The switch
        // comes at the next packet, based on it.
        CHECK(peer->readPacket() == source.frames[0].packet);
        CHECK(peer->readPacket() == "{=" + std::string(stream::streamModeName(mode)) + "@0}");
        REQUIRE(peer->send("{1}"));
        const std::string rest = peer->readToEnd();
        CHECK(rest == expectedAfterFirstFrame(source, settings.encoding, track) + "{-2}");
        if (mode == StreamMode::Keyframes) CHECK(rest.size() < allPackets(source).size());
        const auto status = onlyClient(*server);
        REQUIRE(status);
        CHECK(status->mode == mode);
        CHECK(log.contains("offered {changes,keyframes,live}; sending " +
                           std::string(stream::streamModeName(mode)) + " after 1 paper packet"));
    }
}

TEST_CASE("a hello for another mode, an unknown one, or to a paper server falls back to paper") {
    const stream::StreamSource source = risingAndFalling();
    struct Case {
        StreamMode server_mode;
        std::string hello;
    };
    for (const Case& c :
         {Case{StreamMode::Keyframes, "{?changes}"}, Case{StreamMode::Changes, "{?teleport}"},
          Case{StreamMode::Full, "{?changes,keyframes}"},
          Case{StreamMode::Live, "{?changes,keyframes}"}, Case{StreamMode::Keyframes, "{?live}"}}) {
        CAPTURE(c.hello);
        ServerLog log;
        auto server = startServer(source, log, serving(c.server_mode));
        auto peer = RawPeer::connect(server->port());
        REQUIRE(peer->send(c.hello));
        CHECK(peer->readPacket() == source.frames[0].packet);
        CHECK(peer->readPacket() == "{=full}");
        REQUIRE(peer->send("{1}"));
        CHECK(peer->readToEnd() ==
              allPackets(source).substr(source.frames[0].packet.size()) + "{-2}");
        const auto status = onlyClient(*server);
        REQUIRE(status);
        CHECK(status->mode == StreamMode::Full);
        CHECK(status->errors == 0);
    }
}

TEST_CASE("a second hello is ignored, and a script needs --rate for an extension mode") {
    ServerLog log;
    const stream::StreamSource source = risingAndFalling();
    auto server = startServer(source, log, serving(StreamMode::Changes));
    auto peer = RawPeer::connect(server->port());
    REQUIRE(peer->send("{?changes}{?changes}"));
    CHECK(peer->readPacket() == source.frames[0].packet);
    CHECK(peer->readPacket() == "{=changes@0}");
    REQUIRE(peer->send("{1}"));
    CHECK(peer->readToEnd().find("{=") == std::string::npos);
    CHECK(log.contains("a second hello; ignored"));

    // The problems the server refuses to start with, as data.
    auto refusal = [](const stream::ServerSettings& settings) {
        try {
            Server refused(stream::parseScript("1\n2\n", "two.txt", nullptr), settings);
        } catch (const stream::ServerError& error) {
            return error.problems();
        }
        return std::vector<stream::ServerProblem>{};
    };
    stream::ServerSettings untimed = serving(StreamMode::Keyframes);
    const auto no_pace = refusal(untimed);
    REQUIRE(no_pace.size() == 1);
    CHECK(no_pace[0].field == stream::ServerField::Mode);
    CHECK(no_pace[0].related == stream::ServerField::Rate);
    CHECK(no_pace[0].message.find("two.txt is a script, so give it a pace with {related} HZ") !=
          std::string::npos);
    untimed.rate_hz = 10.0;
    CHECK_NOTHROW(Server(stream::parseScript("1\n2\n", "two.txt", nullptr), untimed));
    untimed.encoding.tolerance = 0.0;
    const auto no_tolerance = refusal(untimed);
    REQUIRE(no_tolerance.size() == 1);
    CHECK(no_tolerance[0].field == stream::ServerField::Tolerance);
}

TEST_CASE(
    "a player that offers extensions plays a paper-only server, and one that offers none "
    "sends only acknowledgements") {
    for (bool offer : {true, false}) {
        CAPTURE(offer);
        RawListener listener;
        ManualClock clock;
        Player player(
            offeringSettings(listener.port(), offer ? std::vector<StreamMode>{StreamMode::Changes,
                                                                              StreamMode::Keyframes}
                                                    : std::vector<StreamMode>{}),
            testResources(), clock);
        player.start();
        auto server = listener.accept();
        REQUIRE(server->send("{1,12}"));
        // The paper's server ignores what it does not know: the hello is just bytes to it.
        if (offer) CHECK(server->readPacket() == "{?changes,keyframes}");
        CHECK(server->readPacket() == "{1}");
        REQUIRE(server->send("{-2}"));
        playToEnd(player, clock, 1ms);
        const PlayerSnapshot snapshot = player.snapshot();
        CHECK(snapshot.connection == ConnectionState::Ended);
        CHECK(snapshot.stream_mode.empty());
        CHECK(snapshot.counters.packets_played == 1);
        CHECK(snapshot.counters.errors == 0);
        CHECK(snapshot.counters.bytes_sent == (offer ? 20u + 3u : 3u));
    }
}

TEST_CASE("a player rejects timed frames it did not negotiate, acknowledging each") {
    RawListener listener;
    ManualClock clock;
    Player player(offeringSettings(listener.port(), {}), testResources(), clock);
    player.start();
    auto server = listener.accept();
    REQUIRE(server->send("{=keyframes}{@0,12}"));
    CHECK(server->readPacket() == "{1}");
    REQUIRE(server->send("{5}{-2}"));
    CHECK(server->readPacket() == "{1}");
    playToEnd(player, clock, 1ms);
    const PlayerSnapshot snapshot = player.snapshot();
    CHECK(snapshot.counters.packets_rejected == 1);
    CHECK(snapshot.counters.packets_played == 1);
    CHECK(snapshot.stream_mode.empty());
}

TEST_CASE("changes, keyframes and live play end to end, every packet once") {
    const stream::StreamSource source = risingAndFalling();
    const stream::AuTrack track = stream::trackOf(source, stream::frameTimes(source, std::nullopt));
    for (StreamMode mode : {StreamMode::Changes, StreamMode::Keyframes, StreamMode::Live}) {
        CAPTURE(stream::streamModeName(mode));
        const stream::ServerSettings settings = serving(mode);
        ServerLog log;
        auto server = startServer(source, log, settings);
        ManualClock clock;
        Player player(offeringSettings(server->port(), {mode}), testResources(), clock);
        player.start();
        const std::vector<std::string> reached = playToEnd(player, clock, 1ms);
        const PlayerSnapshot snapshot = player.snapshot();
        CHECK(snapshot.connection == ConnectionState::Ended);
        CHECK(snapshot.stream_mode == stream::streamModeName(mode));
        CHECK(snapshot.counters.errors == 0);
        const auto status = onlyClient(*server);
        REQUIRE(status);
        CHECK(snapshot.counters.packets_played == status->packets_sent);
        CHECK(reached.size() == status->packets_sent);
        // The last key frame is the AU set the offline encoder's packets leave the player with.
        stream::StreamDecoder decoder(1ms);
        decoder.paper(facs::parseExpression(source.frames[0].packet));
        stream::ExtensionPacket accept;
        accept.type = stream::ExtensionPacket::Type::Accept;
        accept.mode = mode;
        accept.seconds = 0.0;
        decoder.accept(accept);
        stream::PacketAssembler assembler(stream::Sender::Server);
        for (const stream::WireEvent& event :
             assembler.feed(expectedAfterFirstFrame(source, settings.encoding, track)))
            decoder.timed(event.extension);
        REQUIRE_FALSE(reached.empty());
        CHECK(reached.back() == facs::formatPacket({decoder.holds()}));
    }
}

TEST_CASE("a key frame's time, not Player Speed, times its transition") {
    // Frame 0 goes out as paper (played at Player Speed, 100 ms); the next two as key frames at
    // 0.2 s and 0.6 s, so their transitions last 200 ms and 400 ms.
    const stream::StreamSource source = timedScript("12:0.2\n12\n{}\n", {0.0, 0.2, 0.6});
    ServerLog log;
    auto server = startServer(source, log, serving(StreamMode::Keyframes));
    ManualClock clock;
    Player player(offeringSettings(server->port(), {StreamMode::Keyframes}, 100), testResources(),
                  clock);
    player.start();
    REQUIRE(waitUntil(player, [](const PlayerSnapshot& s) {
        return s.connection == ConnectionState::Ended && s.counters.packets_received == 3 &&
               s.playout_fill == 1;
    }));
    const std::size_t smile = 2;
    stream::PlaybackFrame frame = player.update();  // {12A} over 100 ms
    CHECK(frame.key_frame == "{12A}");
    REQUIRE(waitUntil(player, [](const PlayerSnapshot& s) { return s.playout_fill == 2; }));
    clock.advance(100ms);
    frame = player.update();
    CHECK(frame.reached == std::vector<std::string>{"{12A}"});
    CHECK(frame.key_frame == "{12}");
    clock.advance(100ms);
    frame = player.update();
    CHECK(frame.progress == doctest::Approx(0.5));
    CHECK(frame.activations[smile] == doctest::Approx(0.6f));
    clock.advance(100ms);
    frame = player.update();
    CHECK(frame.reached == std::vector<std::string>{"{12}"});
    CHECK(frame.key_frame == "{}");
    clock.advance(200ms);
    frame = player.update();
    CHECK(frame.progress == doctest::Approx(0.5));
    CHECK(frame.activations[smile] == doctest::Approx(0.5f));
    clock.advance(200ms);
    frame = player.update();
    CHECK(frame.reached == std::vector<std::string>{"{}"});
    // The reader publishes the emptied Receiver on its own thread, so the session reads as
    // finished at most a moment after the last key frame is reached.
    CHECK(waitUntil(player, [](const PlayerSnapshot& s) { return s.finished; }));
    const PlayerSnapshot done = player.snapshot();
    CHECK(done.stream_mode == "keyframes");
    const auto received = [&](const std::string& text) {
        return std::any_of(done.log.begin(), done.log.end(), [&](const stream::LogEntry& e) {
            return e.direction == stream::LogDirection::Received && e.text == text;
        });
    };
    CHECK(received("{=keyframes@0}"));
    CHECK(received("{@0.2,12}"));
    CHECK(received("{@0.6,12:0}"));
}

TEST_CASE("the real clip plays end to end in every extension mode") {
    const std::filesystem::path fixture = std::filesystem::path(FACSIMILE_TEST_SHARED_DIR) /
                                          "fixtures" / "openface" / "facsvatar-demo-raw.csv";
    if (!std::filesystem::exists(fixture)) {
        facsimile::test::skip("the OpenFace fixture is not at " + fixture.string());
        return;
    }
    const stream::StreamSource source = stream::loadSource(fixture, nullptr);
    for (StreamMode mode : {StreamMode::Changes, StreamMode::Keyframes, StreamMode::Live}) {
        CAPTURE(stream::streamModeName(mode));
        stream::ServerSettings settings = serving(mode, 0.1);
        settings.rate_hz = 1000.0;  // the clip's own 25 fps would take 20 s
        ServerLog log;
        auto server = startServer(source, log, settings);
        ManualClock clock;
        Player player(offeringSettings(server->port(), {mode}), testResources(), clock);
        player.start();
        const std::vector<std::string> reached = playToEnd(player, clock, 1ms);
        const PlayerSnapshot snapshot = player.snapshot();
        CHECK(snapshot.connection == ConnectionState::Ended);
        CHECK(snapshot.counters.packets_rejected == 0);
        const auto status = onlyClient(*server);
        REQUIRE(status);
        CHECK(status->mode == mode);
        CHECK(reached.size() == status->packets_sent);
        // Nearly every frame of the clip changes some AU by a step; key frames are far fewer.
        CHECK(status->packets_sent <= source.frames.size());
        if (mode != StreamMode::Changes) CHECK(status->packets_sent < source.frames.size() / 2);
        CHECK(status->bytes_sent < source.totalBytes());
    }
}
