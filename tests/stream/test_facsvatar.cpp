// FACSvatar both ways, on loopback: the three-frame message codec, a publisher of our own (a
// bridge's AU output) feeding `serve facsvatar://`, and `--facsvatar-out` read back by a
// subscriber of our own bound where FACSvatar's bridge listens.

#include <doctest/doctest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>
#include <zmq.hpp>
#include <zmq_addon.hpp>

#include "net_fixture.hpp"
#include "stream/facsvatar.hpp"
#include "stream/facsvatar_publisher.hpp"
#include "stream/facsvatar_receiver.hpp"
#include "stream/live_feed.hpp"

using namespace net_fixture;
using namespace facsimile;

namespace {

std::string refusal(const std::vector<std::string>& frames) {
    try {
        stream::decodeFacsvatar(frames);
    } catch (const stream::FacsvatarError& error) {
        return error.what();
    }
    return "accepted";
}

/// A ZeroMQ socket bound to a free loopback port; returns "tcp://127.0.0.1:PORT".
std::string bindLoopback(zmq::socket_t& socket) {
    socket.bind("tcp://127.0.0.1:*");
    return socket.get(zmq::sockopt::last_endpoint);
}

void sendFrames(zmq::socket_t& socket, const std::vector<std::string>& frames) {
    for (std::size_t i = 0; i < frames.size(); ++i)
        socket.send(zmq::buffer(frames[i]),
                    i + 1 < frames.size() ? zmq::send_flags::sndmore : zmq::send_flags::none);
}

}  // namespace

TEST_CASE("facsvatar: a message's au_r, confidence and gaze become an AU set") {
    const stream::FacsvatarMessage message = stream::decodeFacsvatar(
        std::vector<std::string>{"openface.p0.demo", "17000000000000000",
                                 R"({"frame": 3, "timestamp": 0.12, "confidence": 0.98,
            "au_r": {"AU01": 0.2, "AU12": 0.75, "AU45": 0.02},
            "gaze": {"gaze_angle_x": -0.3, "gaze_angle_y": -0.1},
            "pose": {"pose_Rx": 0.1, "pose_Ry": 0.0, "pose_Rz": 0.0}})"});
    CHECK(message.kind == stream::FacsvatarMessage::Kind::Face);
    CHECK(message.topic == "openface.p0.demo");
    CHECK(message.ticks == 17000000000000000ull);
    // The bridge's gaze rule: x < 0 -> AU 61 at -x; y < 0 -> AU 64 at -y.
    CHECK(facs::formatPacket(message.expression) == "{1A,12:0.75,61:0.3,64:0.1}");

    const stream::FacsvatarMessage low = stream::decodeFacsvatar(
        std::vector<std::string>{"t", "1", R"({"confidence": 0.5, "au_r": {"AU12": 1.0}})"});
    CHECK(low.kind == stream::FacsvatarMessage::Kind::LowConfidence);
    const stream::FacsvatarMessage end =
        stream::decodeFacsvatar(std::vector<std::string>{"t", "", ""});
    CHECK(end.kind == stream::FacsvatarMessage::Kind::End);
}

TEST_CASE("facsvatar: every malformed message is refused with its reason") {
    CHECK(refusal({"t", "1"}) == "2 frames; FACSvatar sends 3 (topic, timestamp, json)");
    CHECK(refusal({"t", "12a", "{}"}) == "the timestamp frame is not decimal digits");
    CHECK(refusal({"t", "1", "{"}) == "the json frame is not JSON");
    CHECK(refusal({"t", "1", "[]"}) == "the json frame is not a JSON object");
    CHECK(refusal({"t", "1", R"({"au_r": {"smile": 1}})"}) ==
          "'au_r': 'smile' is not an AU key (AU01...)");
    CHECK(refusal({"t", "1", R"({"au_r": {"AU03": 1}})"}) == "'au_r': 'AU03' is not a FACS code");
    CHECK(refusal({"t", "1", R"({"au_r": {"AU12": "x"}})"}) == "'au_r'.AU12 is not a number");
    CHECK(refusal({"t", "1", R"({"confidence": "high"})"}) == "'confidence' is not a number");
    CHECK(
        refusal({"t", "1", std::string(stream::kMaxFacsvatarMessageBytes, ' ')}).find("over the") !=
        std::string::npos);
    CHECK(refusal({"t", "1", R"({"au_r": {"AU12": 0.5}})"}) == "accepted");
}

TEST_CASE("facsvatar: our messages read back through FACSvatar's own keys") {
    const std::array<std::string, 3> frames = stream::encodeFacsvatar(
        "facsimile.p0", 123, 7, 0.25, facs::parseExpression("{L12B,R12C,26}"), {1, 12, 26});
    CHECK(frames[0] == "facsimile.p0");
    CHECK(frames[1] == "123");
    const nlohmann::json json = nlohmann::json::parse(frames[2]);
    CHECK(json["frame"] == 7);
    CHECK(json["timestamp"] == 0.25);
    CHECK(json["confidence"] == 1.0);
    CHECK(json["au_r"]["AU01"] == 0.0);
    CHECK(json["au_r"]["AU12"].get<double>() == doctest::Approx(0.6));  // the larger side
    CHECK(json["au_r"]["AU26"] == 1.0);
    // And our own decoder agrees.
    CHECK(facs::formatPacket(stream::decodeFacsvatar(frames).expression) == "{12C,26}");
    CHECK(stream::facsvatarEnd("x") == std::array<std::string, 3>{"x", "", ""});
}

TEST_CASE("facsvatar in: a bridge of our own publishes; serve streams what the subscriber gets") {
    zmq::context_t context;
    zmq::socket_t bridge(context, zmq::socket_type::pub);
    const std::string endpoint = bindLoopback(bridge);
    ServerLog log;
    stream::FacsvatarReceiver receiver(endpoint, "openface", stream::CalibratedFilter(),
                                       log.sink());
    receiver.start();
    auto server_owner = startLiveServer(receiver.feed(), log);
    stream::Server& server = *server_owner;
    auto peer = RawPeer::connect(server.port());
    REQUIRE(eventually([&] { return receiver.feed()->cursorsOpened() == 1; }));
    // A subscription takes effect some time after connecting: repeat the first message until
    // one is received (ZeroMQ's "slow joiner"), then everything is delivered in order.
    REQUIRE(eventually([&] {
        sendFrames(bridge, {"openface.p0", "1", R"({"au_r": {"AU06": 0.5, "AU12": 0.8}})"});
        return receiver.counters().faces > 0;
    }));
    CHECK(peer->readPacket() == "{6:0.5,12D}");
    sendFrames(bridge, {"elsewhere", "2", R"({"au_r": {"AU02": 1}})"});  // another topic
    sendFrames(bridge, {"openface.p0", "3", "not json"});
    sendFrames(bridge, {"openface.p0", "4", R"({"confidence": 0.2})"});
    sendFrames(bridge, {"openface.p0", "", ""});
    sendFrames(bridge, {"openface.p0", "5", R"({"au_r": {"AU01": 0.3}})"});
    // Read on (the first message may have gone more than once) to the last one's packet.
    std::string packet;
    for (int i = 0; i < 1000 && packet != "{1:0.3}"; ++i) {
        REQUIRE(peer->send("{1}"));
        packet = peer->readPacket();
        if (packet != "{6:0.5,12D}" && packet != "{1:0.3}") break;
    }
    CHECK(packet == "{1:0.3}");
    CHECK(receiver.counters().malformed == 1);
    CHECK(receiver.counters().no_face == 1);
    CHECK(receiver.streamsEnded() == 1);
    CHECK(log.contains("facsvatar: message on 'openface.p0' refused: the json frame is not JSON"));
    CHECK(log.contains("'openface.p0' ended its stream; still subscribed"));
    // Everything received is a face but those three: the other topic never arrived.
    CHECK(receiver.counters().received == receiver.counters().faces + 3);
    server.stop();
    receiver.stop();
}

TEST_CASE("facsvatar out: a live feed is published in FACSvatar's format to a bridge of our own") {
    zmq::context_t context;
    zmq::socket_t bridge(context, zmq::socket_type::sub);
    bridge.set(zmq::sockopt::subscribe, "");
    const std::string endpoint = bindLoopback(bridge);
    auto feed = std::make_shared<stream::LiveFeed>("test feed");
    stream::FacsvatarOutSettings settings;
    settings.endpoint = endpoint;
    stream::FacsvatarPublisher publisher(feed, settings, {});
    publisher.start();
    // Until the bridge's subscription reaches the publisher, its messages are dropped: push
    // frames until one arrives.
    std::vector<zmq::message_t> parts;
    REQUIRE(eventually([&] {
        feed->push("{12:0.5,61}", 0.0);
        parts.clear();
        return zmq::recv_multipart(bridge, std::back_inserter(parts), zmq::recv_flags::dontwait)
            .has_value();
    }));
    REQUIRE(parts.size() == 3);
    CHECK(parts[0].to_string() == "facsimile.p0");
    CHECK(parts[1].to_string().find_first_not_of("0123456789") == std::string::npos);
    const nlohmann::json json = nlohmann::json::parse(parts[2].to_string());
    CHECK(json["au_r"]["AU12"] == 0.5);
    CHECK(json["au_r"]["AU61"] == 1.0);
    CHECK(json["au_r"]["AU45"] == 0.0);  // OpenFace's AUs are always there
    CHECK(json["confidence"] == 1.0);
    publisher.stop();
    CHECK(publisher.messagesSent() > 0);
}

TEST_CASE("facsvatar out: a recording ends with FACSvatar's end-of-stream message") {
    zmq::context_t context;
    zmq::socket_t bridge(context, zmq::socket_type::sub);
    bridge.set(zmq::sockopt::subscribe, "");
    const std::string endpoint = bindLoopback(bridge);
    // A script needs a pace.
    auto script = std::make_shared<stream::RecordedSource>(
        stream::parseScript("12\n26\n", "two.txt", nullptr));
    stream::FacsvatarOutSettings settings;
    settings.endpoint = endpoint;
    CHECK_THROWS_WITH_AS(stream::FacsvatarPublisher(script, settings, {}),
                         doctest::Contains("two.txt is a script, so give it a pace with --rate"),
                         stream::SourceError);
    settings.rate_hz = 200.0;
    settings.loop = true;  // until the subscription is through, passes may be dropped
    stream::FacsvatarPublisher publisher(script, settings, {});
    publisher.start();
    std::vector<std::string> packets;
    REQUIRE(eventually([&] {
        std::vector<zmq::message_t> parts;
        while (zmq::recv_multipart(bridge, std::back_inserter(parts), zmq::recv_flags::dontwait)) {
            const nlohmann::json json = nlohmann::json::parse(parts[2].to_string());
            packets.push_back(json["au_r"]["AU12"] == 1.0 ? "12" : "26");
            parts.clear();
        }
        return packets.size() >= 4;
    }));
    publisher.stop();
    // Passes alternate 12, 26 in order.
    for (std::size_t i = 1; i < packets.size(); ++i) CHECK(packets[i] != packets[i - 1]);

    stream::FacsvatarOutSettings once = settings;
    once.loop = false;
    once.rate_hz = 1000.0;
    zmq::socket_t second(context, zmq::socket_type::sub);
    second.set(zmq::sockopt::subscribe, "");
    once.endpoint = bindLoopback(second);
    stream::FacsvatarPublisher single(script, once, {});
    single.start();
    REQUIRE(eventually([&] { return single.ended(); }));
    CHECK(single.messagesSent() == 2);
    single.stop();
}
