// serve --follow: an OpenFace CSV written while it is served, by a writer of our own in the
// test, the way FeatureExtraction writes it (header with the first frame, rows in pieces, the
// whole file truncated and rewritten at the end of the run).

#include <doctest/doctest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "net_fixture.hpp"
#include "stream/openface_follower.hpp"

using namespace net_fixture;
using namespace facsimile;

namespace {

void append(const std::filesystem::path& path, const std::string& bytes) {
    std::ofstream file(path, std::ios::binary | std::ios::app);
    file << bytes;
}

}  // namespace

TEST_CASE("follow: waits for the file and its header, keeps a partial row, stops at the rewrite") {
    const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                       ("facsimile-follow-" + std::to_string(::getpid()) + ".csv");
    std::filesystem::remove(path);
    ServerLog log;
    stream::OpenFaceFollower follower(path, {}, log.sink());
    follower.start();
    stream::ServerSettings settings;
    settings.window = 8;
    auto server = startLiveServer(follower.feed(), log, settings);
    auto peer = RawPeer::connect(server->port());
    REQUIRE(eventually([&] { return follower.feed()->cursorsOpened() == 1; }));
    CHECK(log.waitFor("waiting for OpenFace to create it"));

    append(path, "");  // created, still empty: OpenFace writes the header with the first frame
    append(path, "frame, face_id, timestamp, confidence, success, AU01_r, AU12_r\n");
    append(path, "1, 0, 0.000, 0.98, 1, 2.50, 4.00\n2, 0, 0.0");  // a row cut mid-way
    CHECK(peer->readPacket() == "{1:0.5,12D}");
    CHECK(log.contains("header read"));
    append(path, "40, 0.97, 1, 0.00, 5.00\n");  // the rest of row 2
    CHECK(peer->readPacket() == "{12}");
    append(path, "3, 0, 0.080, 0.97, 1, oops, 5.00\n4, 0, 0.120, 0.0, 0, 0, 0\n");
    CHECK(peer->readPacket() == "{}");  // no face: the neutral packet, as for a recording
    CHECK(follower.counters().malformed == 1);
    CHECK(log.contains(":4: column 'AU01_r': 'oops' is not a number; row skipped"));
    CHECK(follower.counters().faces == 3);

    // The end-of-run rewrite: truncated, then the rows again with other values.
    { std::ofstream truncate(path, std::ios::binary | std::ios::trunc); }
    append(path,
           "frame, face_id, timestamp, confidence, success, AU01_r, AU12_r\n"
           "1, 0, 0.000, 0.98, 1, 1.00, 1.00\n");
    REQUIRE(eventually([&] { return follower.rewriteSeen(); }));
    REQUIRE(peer->send("{1}{1}{1}"));
    CHECK(peer->readPacket() == "{-2}");  // the clip is not played twice
    CHECK(log.contains("rewritten from the start (OpenFace's end-of-run pass) after 3 frames"));
    CHECK(follower.counters().faces == 3);
    server->stop();
    follower.stop();
    std::filesystem::remove(path);
}

TEST_CASE("follow: a rewrite that regrows past the old end within one look is still noticed") {
    const std::filesystem::path path =
        std::filesystem::temp_directory_path() /
        ("facsimile-follow-regrow-" + std::to_string(::getpid()) + ".csv");
    const std::string header = "frame,face_id,timestamp,confidence,success,AU12_r\n";
    {
        std::ofstream file(path, std::ios::binary | std::ios::trunc);
        file << header << "1,0,0.000,0.98,1,1.00\n";
    }
    ServerLog log;
    stream::OpenFaceFollower follower(path, {}, log.sink());
    follower.start();
    REQUIRE(eventually([&] { return follower.counters().faces == 1; }));
    // Truncated and written again, longer, all before the follower's next look can tell.
    {
        std::ofstream file(path, std::ios::binary | std::ios::trunc);
        file << header << "1,0,0.000,0.98,1,2.00\n2,0,0.040,0.98,1,2.00\n";
    }
    REQUIRE(eventually([&] { return follower.rewriteSeen(); }));
    CHECK(follower.counters().faces == 1);
    follower.stop();
    std::filesystem::remove(path);
}
