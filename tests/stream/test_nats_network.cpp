// A stream through NATS on loopback (docs/scaling.md): published on one node of a 3-node
// nats-server cluster the test starts itself, relayed from the other two to players over the
// paper's protocol, and node 2 killed mid-stream. Also a late joiner in the changes mode, a
// publisher that vanishes, an unreachable server and a player subscribed directly. Skipped where
// nats-server cannot run at all.

#include <doctest/doctest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "nats_cluster.hpp"
#include "net_fixture.hpp"
#include "skip.hpp"
#include "stream/nats_publisher.hpp"
#include "stream/nats_relay.hpp"

using namespace facsimile;
using namespace net_fixture;
using nats_fixture::Cluster;
using stream::ManualClock;

namespace {

/// A relay's player sees at most this gap when the relay's node dies: the library notices the
/// closed socket at once and tries the next member after its reconnect wait (100 ms), plus the
/// frames in flight. Measured near 0.2 s (docs/scaling.md); the bound leaves room for sanitizers.
constexpr auto kFailoverBound = 2s;

/// nats-server's path, or skips the test (returns nullopt) where it cannot run.
std::optional<std::string> natsServer() {
    std::string why;
    std::optional<std::string> program = nats_fixture::natsServerProgram(why);
    if (!program) facsimile::test::skip(why);
    return program;
}

/// Frame i carries AU 1 at (i % 99 + 1) / 100 and AU 2 at (i / 99 + 1) / 100: a player can tell
/// which frame each packet is.
stream::StreamSource numbered(int count) {
    std::string text;
    for (int i = 0; i < count; ++i)
        text += "1:" + std::to_string((i % 99 + 1) / 100.0) +
                "+2:" + std::to_string((i / 99 + 1) / 100.0) + "\n";
    return stream::parseScript(text, "numbered.txt", nullptr);
}

/// The frame number of a packet of numbered(); -1 for anything else.
int frameNumber(const std::string& packet) {
    int au1 = 0, au2 = 0;
    try {
        for (const facs::AuActivation& unit : facs::parseExpression(packet).units) {
            const int hundredths = static_cast<int>(std::lround(unit.intensity * 100.0f));
            if (unit.au == 1) au1 = hundredths;
            if (unit.au == 2) au2 = hundredths;
        }
    } catch (const facs::NotationError&) {
        return -1;
    }
    if (au1 < 1 || au2 < 1) return -1;
    return (au2 - 1) * 99 + (au1 - 1);
}

stream::NatsAddress at(const std::string& servers, const std::string& subject) {
    return stream::parseNatsAddress("nats://" + servers + "/" + subject);
}

/// A paper client on its own thread: acknowledges every packet until {-2}, noting each packet's
/// frame number and arrival.
class TimedPeer {
  public:
    explicit TimedPeer(std::uint16_t port) : peer_(RawPeer::connect(port)) {
        thread_ = std::thread([this] {
            while (true) {
                const std::string packet = peer_->readPacket();
                if (packet.empty()) return;  // closed without an end, or kTimeout
                if (packet == "{-2}") {
                    ended_ = true;
                    return;
                }
                frames_.push_back(frameNumber(packet));
                arrivals_.push_back(SteadyClock::now());
                if (!peer_->send("{1}")) return;
            }
        });
    }
    ~TimedPeer() { join(); }
    void join() {
        if (thread_.joinable()) thread_.join();
    }
    // Read after join() only.
    const std::vector<int>& frames() const { return frames_; }
    bool ended() const { return ended_; }
    bool strictlyIncreasing() const {
        return std::adjacent_find(frames_.begin(), frames_.end(), std::greater_equal<int>()) ==
               frames_.end();
    }
    /// The longest time between two packets.
    std::chrono::milliseconds longestGap() const {
        SteadyClock::duration longest{};
        for (std::size_t i = 1; i < arrivals_.size(); ++i)
            longest = std::max(longest, arrivals_[i] - arrivals_[i - 1]);
        return std::chrono::duration_cast<std::chrono::milliseconds>(longest);
    }

  private:
    std::unique_ptr<RawPeer> peer_;
    std::thread thread_;
    std::vector<int> frames_;
    std::vector<SteadyClock::time_point> arrivals_;
    bool ended_ = false;
};

std::unique_ptr<stream::Server> relayServer(std::shared_ptr<stream::NatsRelaySource> relay,
                                            ServerLog& log) {
    stream::ServerSettings settings;
    settings.host = "127.0.0.1";
    settings.port = 0;
    settings.threads = 2;
    auto server = std::make_unique<stream::Server>(relay, settings, log.sink());
    server->start();
    return server;
}

}  // namespace

TEST_CASE("NATS: published on node 1 and relayed from nodes 2 and 3 while node 2 dies mid-stream") {
    const std::optional<std::string> program = natsServer();
    if (!program) return;
    Cluster cluster(*program, 3);
    const std::string subject = "face.failover";
    ServerLog log_a, log_b, log_publisher;

    // Relay A prefers node 2 and may fall back on node 3; relay B is on node 3.
    auto relay_a = std::make_shared<stream::NatsRelaySource>(
        at(cluster.server(1) + "," + cluster.server(2), subject), stream::NatsRelaySettings{},
        log_a.sink());
    auto relay_b = std::make_shared<stream::NatsRelaySource>(
        at(cluster.server(2), subject), stream::NatsRelaySettings{}, log_b.sink());
    relay_a->start();
    relay_b->start();
    CHECK(relay_a->connectedUrl().find(std::to_string(cluster.clientPort(1))) != std::string::npos);
    auto server_a = relayServer(relay_a, log_a);
    auto server_b = relayServer(relay_b, log_b);
    std::vector<std::unique_ptr<TimedPeer>> players_a, players_b;
    for (int i = 0; i < 3; ++i) players_a.push_back(std::make_unique<TimedPeer>(server_a->port()));
    for (int i = 0; i < 3; ++i) players_b.push_back(std::make_unique<TimedPeer>(server_b->port()));
    REQUIRE(log_a.waitFor("(client 3)"));
    REQUIRE(log_b.waitFor("(client 3)"));
    // A fourth player of relay B pauses after its first packet and never resumes: it holds up
    // nobody (each player has its own cursor and flow control).
    auto paused = RawPeer::connect(server_b->port());
    REQUIRE(log_b.waitFor("(client 4)"));
    // A subscription's interest reaches the other nodes a moment after it is made: probe from
    // node 1 until both relays hear it (each reports the probe as not the stream's).
    {
        stream::NatsConnection probe(at(cluster.server(0), subject), {});
        REQUIRE(eventually([&] {
            probe.publish("probe");
            probe.flush(2000ms);
            return relay_a->counters().invalid > 0 && relay_b->counters().invalid > 0;
        }));
    }
    // The counter is raised before the message is logged: wait for the line, not just the count.
    CHECK(log_a.waitFor("relay face.failover: message 'probe': "));

    // 250 frames at 50 Hz: 5 s.
    const int frames = 250;
    stream::NatsPublisherSettings publishing;
    publishing.rate_hz = 50.0;
    stream::NatsPublisher publisher(std::make_shared<stream::RecordedSource>(numbered(frames)),
                                    at(cluster.server(0), subject), publishing,
                                    log_publisher.sink());
    publisher.start();
    REQUIRE(frameNumber(paused->readPacket()) == 0);
    REQUIRE(paused->send("{-1}{1}"));

    REQUIRE(eventually([&] { return relay_a->counters().frames >= 60; }));
    cluster.stop(1, SIGKILL);  // node 2 crashes
    REQUIRE(eventually([&] { return relay_a->counters().reconnects >= 1; }));
    CHECK(relay_a->connectedUrl().find(std::to_string(cluster.clientPort(2))) != std::string::npos);

    for (auto& player : players_a) player->join();
    for (auto& player : players_b) player->join();
    // The publisher marks itself finished after flushing its end message, which the relays may
    // already have passed on to the players (a flush under ASan can outlast their delivery).
    CHECK(eventually([&] { return publisher.finished(); }));
    const stream::NatsRelayCounters a = relay_a->counters();
    const stream::NatsRelayCounters b = relay_b->counters();
    CHECK(a.ended);
    CHECK(a.end_reason == "the publisher ended the stream");
    CHECK(a.duplicates == 0);
    CHECK(b.missed == 0);
    CHECK(b.frames == frames);
    CHECK(log_a.waitFor("NATS: reconnected to nats://127.0.0.1:" +
                         std::to_string(cluster.clientPort(2))));
    for (std::size_t i = 0; i < players_a.size(); ++i) {
        const TimedPeer& player = *players_a[i];
        INFO("relay A, player " << i + 1 << ": " << player.frames().size()
                                << " frames, longest gap " << player.longestGap().count() << " ms, "
                                << a.missed << " lost in the failover");
        CHECK(player.ended());
        CHECK(player.strictlyIncreasing());
        REQUIRE_FALSE(player.frames().empty());
        CHECK(player.frames().front() == 0);
        CHECK(player.frames().back() == frames - 1);
        CHECK(player.frames().size() + a.missed >= static_cast<std::size_t>(frames));
        CHECK(player.longestGap() <= kFailoverBound);
        MESSAGE("relay A player " << i + 1 << ": longest gap " << player.longestGap().count()
                                  << " ms, " << a.missed << " messages lost in the failover");
    }
    for (std::size_t i = 0; i < players_b.size(); ++i) {
        INFO("relay B, player " << i + 1);
        CHECK(players_b[i]->ended());
        CHECK(players_b[i]->strictlyIncreasing());
        CHECK(players_b[i]->frames().size() == static_cast<std::size_t>(frames));
    }
    const std::optional<stream::ClientStatus> held = clientStatus(*server_b, 4);
    REQUIRE(held);
    CHECK(held->state == stream::ClientState::Paused);
    CHECK(held->packets_sent == 1);
}

TEST_CASE(
    "NATS: a late joiner in the changes mode starts from a whole face within a key interval") {
    const std::optional<std::string> program = natsServer();
    if (!program) return;
    Cluster cluster(*program, 1);
    const std::string subject = "face.late";
    stream::NatsPublisherSettings publishing;
    publishing.rate_hz = 50.0;
    publishing.encoding.mode = stream::StreamMode::Changes;
    publishing.key_interval_seconds = 0.25;
    publishing.encoding.step_hundredths = 1;  // every frame of numbered() changes

    struct Subscriber {
        std::mutex mutex;
        stream::NatsStreamDecoder decoder;
        std::map<double, std::string> frames;  // by time
        std::size_t messages_before_first = 0;
        bool ended = false;
    };
    auto subscribe = [&](Subscriber& subscriber) {
        auto connection = std::make_unique<stream::NatsConnection>(
            at(cluster.server(0), subject), stream::NatsConnectionSettings{});
        connection->subscribe([&subscriber](std::string_view data) {
            std::lock_guard lock(subscriber.mutex);
            stream::NatsStreamDecoder::Frame frame;
            std::string problem;
            const auto outcome = subscriber.decoder.feed(data, frame, problem);
            if (outcome == stream::NatsStreamDecoder::Outcome::Ended) subscriber.ended = true;
            if (outcome != stream::NatsStreamDecoder::Outcome::Frame) {
                if (subscriber.frames.empty()) ++subscriber.messages_before_first;
                return;
            }
            subscriber.frames[frame.seconds] = facs::formatPacket(facs::Expression{frame.aus});
        });
        return connection;
    };
    Subscriber early, late;
    auto early_connection = subscribe(early);
    stream::NatsPublisher publisher(std::make_shared<stream::RecordedSource>(numbered(150)),
                                    at(cluster.server(0), subject), publishing);
    publisher.start();
    REQUIRE(eventually([&] {
        std::lock_guard lock(early.mutex);
        return early.frames.size() >= 40;
    }));
    auto late_connection = subscribe(late);
    REQUIRE(eventually([&] {
        std::lock_guard lock(late.mutex);
        return late.ended;
    }));
    REQUIRE(eventually([&] {
        std::lock_guard lock(early.mutex);
        return early.ended;
    }));
    std::lock_guard lock_early(early.mutex);
    std::lock_guard lock_late(late.mutex);
    CHECK(early.messages_before_first == 0);
    CHECK(early.frames.size() == 150);
    // Deltas skipped before the first key: at most a key interval's worth (12.5 frames) and the
    // key itself.
    CHECK(late.messages_before_first <= 14);
    REQUIRE_FALSE(late.frames.empty());
    CHECK(late.frames.size() < early.frames.size());
    // Every face the late joiner plays is the one the early subscriber played at that time.
    for (const auto& [seconds, packet] : late.frames) {
        const double at_seconds = seconds;  // clang 14 cannot capture a structured binding
        INFO("at " << at_seconds << " s");
        REQUIRE(early.frames.count(seconds) == 1);
        CHECK(early.frames.at(seconds) == packet);
    }
    CHECK(publisher.keysPublished() >= 10);
}

TEST_CASE("NATS: when the publisher vanishes the relay's players get the end code and the reason") {
    const std::optional<std::string> program = natsServer();
    if (!program) return;
    Cluster cluster(*program, 1);
    ServerLog log;
    stream::NatsRelaySettings relaying;
    relaying.publisher_timeout_seconds = 0.5;
    auto relay = std::make_shared<stream::NatsRelaySource>(at(cluster.server(0), "face.gone"),
                                                           relaying, log.sink());
    relay->start();
    auto server = relayServer(relay, log);
    TimedPeer player(server->port());
    REQUIRE(log.waitFor("(client 1)"));
    stream::NatsPublisherSettings publishing;
    publishing.rate_hz = 50.0;
    stream::NatsPublisher publisher(std::make_shared<stream::RecordedSource>(numbered(500)),
                                    at(cluster.server(0), "face.gone"), publishing);
    publisher.start();
    REQUIRE(eventually([&] { return relay->counters().frames >= 10; }));
    publisher.stop();  // gone without an end message
    player.join();
    CHECK(player.ended());
    CHECK(player.strictlyIncreasing());
    CHECK_FALSE(publisher.finished());
    CHECK(relay->counters().end_reason == "no message for 0.5 s (the publisher is gone)");
    // The server logs the end after sending it, so the player may have it first: wait for the lines.
    CHECK(log.waitFor("relay face.gone: no message for 0.5 s (the publisher is gone) after"));
    CHECK(log.waitFor("end of transmission after"));
}

TEST_CASE("NATS: an unreachable server is named in the error, for a relay and for a player") {
    // Nothing listens on a port just probed free.
    const int port = nats_fixture::freePorts(1).front();
    const std::string servers = "127.0.0.1:" + std::to_string(port);
    stream::NatsRelaySource relay(at(servers, "face.none"), stream::NatsRelaySettings{});
    const std::string expected = "cannot connect to NATS at nats://" + servers;
    CHECK_THROWS_WITH_AS(relay.start(), doctest::Contains(expected.c_str()), stream::NatsError);

    ManualClock clock;
    stream::PlayerSettings settings = playerSettings(static_cast<std::uint16_t>(port));
    settings.scheme = "nats";
    settings.subject = "face.none";
    stream::Player player(settings, testResources(), clock);
    player.start();
    CHECK(waitUntil(player, [](const stream::PlayerSnapshot& s) {
        return s.connection == stream::ConnectionState::Failed;
    }));
    CHECK(player.snapshot().last_error.find("cannot connect to NATS at nats://" + servers) !=
          std::string::npos);
}

TEST_CASE("NATS: a player subscribed directly plays every frame once, in order, then ends") {
    const std::optional<std::string> program = natsServer();
    if (!program) return;
    Cluster cluster(*program, 1);
    ManualClock clock;
    stream::PlayerSettings settings =
        playerSettings(static_cast<std::uint16_t>(cluster.clientPort(0)));
    settings.scheme = "nats";
    settings.subject = "face.direct";
    stream::Player player(settings, testResources(), clock);
    player.start();
    REQUIRE(waitUntil(player, [](const stream::PlayerSnapshot& s) {
        return s.connection == stream::ConnectionState::Streaming;
    }));
    stream::NatsPublisherSettings publishing;
    publishing.rate_hz = 100.0;
    const stream::StreamSource source = numbered(30);
    stream::NatsPublisher publisher(std::make_shared<stream::RecordedSource>(source),
                                    at(cluster.server(0), "face.direct"), publishing);
    publisher.start();
    const std::vector<std::string> reached = playToEnd(player, clock, 10ms);
    std::vector<std::string> expected;
    for (const stream::SourceFrame& frame : source.frames) expected.push_back(frame.packet);
    CHECK(reached == expected);
    const stream::PlayerSnapshot snapshot = player.snapshot();
    CHECK(snapshot.connection == stream::ConnectionState::Ended);
    CHECK(snapshot.counters.packets_received == 30);
    CHECK(snapshot.stream_mode == "nats");
}
