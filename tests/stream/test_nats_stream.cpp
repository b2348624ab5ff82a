// A stream on NATS without a server: addresses, subjects, the message format and the decoder's
// handling of loss, duplicates, reorder and a restarted publisher (nats_stream.hpp).

#include <doctest/doctest.h>

#include <stdexcept>
#include <string>

#include "stream/key_frame_source.hpp"
#include "stream/nats_stream.hpp"
#include "stream/player.hpp"

using namespace facsimile;
using stream::NatsMessage;
using stream::NatsStreamDecoder;

namespace {

std::string streamRefusal(const std::string& text) {
    try {
        stream::parseNatsAddress(text);
    } catch (const std::invalid_argument& error) {
        return error.what();
    }
    return "(accepted)";
}

std::string key(std::uint64_t sequence, double seconds, const std::string& packet,
                const std::string& publisher = "p1") {
    return stream::formatNatsMessage(
        {publisher, sequence, NatsMessage::Type::Key, seconds, packet});
}

std::string delta(std::uint64_t sequence, const std::string& packet) {
    return stream::formatNatsMessage({"p1", sequence, NatsMessage::Type::Delta, 0.0, packet});
}

/// The canonical paper packet of a set written in any notation.
std::string canonical(const std::string& text) {
    return facs::formatPacket(facs::parseExpression(text));
}

std::string packetOf(const NatsStreamDecoder::Frame& frame) {
    return facs::formatPacket(facs::Expression{frame.aus});
}

}  // namespace

TEST_CASE("a nats address names cluster members in order and one subject") {
    const stream::NatsAddress one = stream::parseNatsAddress("nats://10.0.0.2:4223/face.alice");
    REQUIRE(one.servers.size() == 1);
    CHECK(one.servers[0].host == "10.0.0.2");
    CHECK(one.servers[0].port == 4223);
    CHECK(one.subject == "face.alice");

    const stream::NatsAddress many = stream::parseNatsAddress("nats://a:4222,b,[::1]:5000/f");
    REQUIRE(many.servers.size() == 3);
    CHECK(many.servers[1].host == "b");
    CHECK(many.servers[1].port == stream::kDefaultNatsPort);
    CHECK(many.servers[2].host == "::1");
    CHECK(stream::formatNatsAddress(many) == "nats://a:4222,b:4222,[::1]:5000/f");
    CHECK(stream::natsServerUrls(many)[0] == "nats://a:4222");
}

TEST_CASE("a bad nats address or subject is refused naming what is wrong") {
    CHECK(streamRefusal("nats://127.0.0.1:4222").find("no subject after the server") !=
          std::string::npos);
    CHECK(streamRefusal("nats://127.0.0.1:4222/face.*").find("wildcard") != std::string::npos);
    CHECK(streamRefusal("nats://127.0.0.1:4222/face.>").find("wildcard") != std::string::npos);
    CHECK(streamRefusal("nats://127.0.0.1:4222/face alice").find("no spaces") != std::string::npos);
    CHECK(streamRefusal("nats://127.0.0.1:4222/face..alice").find("none empty") !=
          std::string::npos);
    CHECK(streamRefusal("nats://127.0.0.1:4222/.face").find("none empty") != std::string::npos);
    CHECK(streamRefusal("nats:///face").find("no server before the subject") != std::string::npos);
    CHECK(streamRefusal("nats://a:4222,,b:4222/face").find("an empty server") != std::string::npos);
    CHECK(streamRefusal("nats://a:99999/face").find("outside 1..65535") != std::string::npos);
    // Every refusal quotes the text and shows the form expected.
    CHECK(streamRefusal("nats://x/").find("'nats://x/'") != std::string::npos);
    CHECK(streamRefusal("nats://x/").find("expected nats://HOST:PORT/SUBJECT") !=
          std::string::npos);
}

TEST_CASE("the player's address parser knows nats and keeps the subject and the other servers") {
    const stream::SourceAddress address =
        stream::parseSourceAddress("nats://127.0.0.1:4222,127.0.0.1:4223/face.alice");
    CHECK(address.scheme == "nats");
    CHECK(address.host == "127.0.0.1");
    CHECK(address.port == 4222);
    CHECK(address.subject == "face.alice");
    REQUIRE(address.more_servers.size() == 1);
    CHECK(address.more_servers[0].port == 4223);
    CHECK(stream::knownSchemes() == "tcp, nats");
    CHECK_THROWS_WITH_AS(stream::parseSourceAddress("nats://127.0.0.1:4222"),
                         doctest::Contains("no subject"), std::invalid_argument);

    stream::PlayerSettings settings;
    settings.scheme = "nats";
    settings.subject = "face.*";
    const std::vector<stream::SettingsProblem> problems = stream::validate(settings);
    REQUIRE(problems.size() == 1);
    CHECK(problems[0].field == stream::PlayerField::Subject);
    CHECK(problems[0].message.find("wildcard") != std::string::npos);
}

TEST_CASE("nats messages read back as written, and a malformed one is refused") {
    const std::string text = key(7, 2.44, "{1,12}");
    CHECK(text == "p1 7 k 2.44 {1,12}");
    const NatsMessage read = stream::parseNatsMessage(text);
    CHECK(read.publisher == "p1");
    CHECK(read.sequence == 7);
    CHECK(read.type == NatsMessage::Type::Key);
    CHECK(read.seconds == doctest::Approx(2.44));
    CHECK(read.packet == "{1,12}");
    CHECK(stream::parseNatsMessage("p1 8 e").type == NatsMessage::Type::End);
    CHECK(stream::parseNatsMessage(delta(9, "{@2.48,12:0}")).packet == "{@2.48,12:0}");

    CHECK_THROWS_WITH_AS(stream::parseNatsMessage("p1 x k 1 {1}"),
                         doctest::Contains("not a whole number from 1"), std::invalid_argument);
    CHECK_THROWS_WITH_AS(stream::parseNatsMessage("p1 0 k 1 {1}"),
                         doctest::Contains("not a whole number from 1"), std::invalid_argument);
    CHECK_THROWS_WITH_AS(stream::parseNatsMessage("p1 3 q {1}"),
                         doctest::Contains("is not k (key), d (delta) or e (end)"),
                         std::invalid_argument);
    CHECK_THROWS_WITH_AS(stream::parseNatsMessage("p1 3 k -1 {1}"),
                         doctest::Contains("not a number of seconds"), std::invalid_argument);
    CHECK_THROWS_WITH_AS(stream::parseNatsMessage("p1 3 k 1"), doctest::Contains("no packet"),
                         std::invalid_argument);
}

TEST_CASE("the decoder builds whole faces from keys and deltas, each frame once and in order") {
    NatsStreamDecoder decoder;
    NatsStreamDecoder::Frame frame;
    std::string problem;
    // A delta before any key cannot be played: the subscriber waits for a whole face.
    CHECK(decoder.feed(delta(1, "{@0.04,1}"), frame, problem) ==
          NatsStreamDecoder::Outcome::Skipped);
    CHECK(decoder.feed(key(2, 0.04, "{1}"), frame, problem) == NatsStreamDecoder::Outcome::Frame);
    CHECK(packetOf(frame) == canonical("1"));
    CHECK(decoder.feed(delta(3, "{@0.08,12B}"), frame, problem) ==
          NatsStreamDecoder::Outcome::Frame);
    CHECK(packetOf(frame) == canonical("1+12B"));
    CHECK(frame.seconds == doctest::Approx(0.08));
    // The key that repeats the set the deltas built plays nothing.
    CHECK(decoder.feed(key(4, 0.08, "{1,12B}"), frame, problem) ==
          NatsStreamDecoder::Outcome::Skipped);
    // A repeat and an older message are dropped.
    CHECK(decoder.feed(delta(3, "{@0.08,12B}"), frame, problem) ==
          NatsStreamDecoder::Outcome::Duplicate);
    CHECK(decoder.feed(delta(2, "{@0.02,5}"), frame, problem) ==
          NatsStreamDecoder::Outcome::Duplicate);
    CHECK(decoder.duplicates() == 2);
    // A lost delta: what follows is unknown until the next key.
    CHECK(decoder.feed(delta(6, "{@0.16,26}"), frame, problem) ==
          NatsStreamDecoder::Outcome::Skipped);
    CHECK(decoder.missed() == 1);
    CHECK_FALSE(decoder.synced());
    CHECK(decoder.feed(key(7, 0.16, "{1,12B,26}"), frame, problem) ==
          NatsStreamDecoder::Outcome::Frame);
    CHECK(decoder.resyncs() == 1);
    CHECK(packetOf(frame) == canonical("1+12B+26"));
    CHECK(decoder.feed("p1 8 e", frame, problem) == NatsStreamDecoder::Outcome::Ended);
}

TEST_CASE("a restarted publisher's times go on after the last frame, never back") {
    NatsStreamDecoder decoder;
    NatsStreamDecoder::Frame frame;
    std::string problem;
    REQUIRE(decoder.feed(key(1, 5.0, "{1}"), frame, problem) == NatsStreamDecoder::Outcome::Frame);
    REQUIRE(decoder.feed(key(1, 0.0, "{5}", "p2"), frame, problem) ==
            NatsStreamDecoder::Outcome::Frame);
    CHECK(frame.seconds >= 5.0);
    REQUIRE(decoder.feed(key(2, 0.5, "{12}", "p2"), frame, problem) ==
            NatsStreamDecoder::Outcome::Frame);
    CHECK(frame.seconds == doctest::Approx(5.5));
    CHECK(decoder.publishers() == 2);
}

TEST_CASE("a message that is not the stream's is reported, not played") {
    NatsStreamDecoder decoder;
    NatsStreamDecoder::Frame frame;
    std::string problem;
    CHECK(decoder.feed("hello", frame, problem) == NatsStreamDecoder::Outcome::Invalid);
    CHECK(problem.find("'hello'") != std::string::npos);
    CHECK(decoder.feed(key(1, 0.0, "{zz}"), frame, problem) == NatsStreamDecoder::Outcome::Invalid);
    CHECK(problem.find("key '{zz}'") != std::string::npos);
    CHECK(decoder.feed(delta(2, "{1}"), frame, problem) == NatsStreamDecoder::Outcome::Invalid);
    CHECK(problem.find("not a timed frame") != std::string::npos);
}
