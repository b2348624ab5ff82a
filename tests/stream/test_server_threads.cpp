// The server's I/O threads (ServerSettings::threads): clients spread over several threads each
// get the whole stream with their own flow control, and stop() ends every thread.

#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "net_fixture.hpp"

using namespace facsimile;
using namespace net_fixture;

TEST_CASE("clients on three server threads each get the whole stream, one paused holding up none") {
    ServerLog log;
    stream::ServerSettings settings;
    settings.threads = 3;
    auto server = startServer(script(40), log, settings);
    // Seven clients: every thread serves two or three.
    std::vector<std::unique_ptr<RawPeer>> peers;
    for (int i = 0; i < 7; ++i) peers.push_back(RawPeer::connect(server->port()));
    // The first pauses after its first packet and stays paused until the others are done.
    const std::string first = peers[0]->readPacket();
    REQUIRE(first == "{1}");
    REQUIRE(peers[0]->send("{-1}{1}"));
    std::string expected;
    const stream::StreamSource packets = script(40);
    for (const stream::SourceFrame& frame : packets.frames) expected += frame.packet;
    for (std::size_t i = 1; i < peers.size(); ++i)
        CHECK_MESSAGE(peers[i]->readToEnd() == expected + "{-2}", "client " << i + 1);
    const std::optional<stream::ClientStatus> paused = clientStatus(*server, 1);
    REQUIRE(paused);
    CHECK(paused->state == stream::ClientState::Paused);
    CHECK(paused->packets_sent == 1);
    // Resumed, it gets the rest.
    REQUIRE(peers[0]->send("{-3}"));
    CHECK(peers[0]->readToEnd() == expected.substr(first.size()) + "{-2}");
    CHECK(server->threadCpuSeconds() > 0.0);
    server->stop();
    CHECK(log.contains("server stopped"));
}

TEST_CASE("stop() closes connections on every server thread") {
    ServerLog log;
    stream::ServerSettings settings;
    settings.threads = 4;
    settings.rate_hz = 5.0;  // slow: every client is mid-stream at the stop
    auto server = startServer(script(100), log, settings);
    std::vector<std::unique_ptr<RawPeer>> peers;
    for (int i = 0; i < 8; ++i) peers.push_back(RawPeer::connect(server->port()));
    REQUIRE(eventually([&] { return log.count("connected (client") == 8; }));
    server->stop();
    for (std::size_t i = 0; i < peers.size(); ++i)
        CHECK_MESSAGE(peers[i]->waitForClose(), "client " << i + 1);
    CHECK(log.count("disconnected: the server is stopping") == 8);
}

TEST_CASE("a thread count outside 1..256 is refused naming the threads") {
    stream::ServerSettings settings;
    settings.threads = 0;
    const std::vector<stream::ServerProblem> problems = stream::validate(settings);
    REQUIRE(problems.size() == 1);
    CHECK(problems[0].field == stream::ServerField::Threads);
    CHECK(problems[0].message == "0 is outside 1..256");
    CHECK_THROWS_WITH_AS(stream::Server(script(3), settings), doctest::Contains("threads 0"),
                         stream::ServerError);
}
