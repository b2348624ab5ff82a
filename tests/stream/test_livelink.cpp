// Live Link Face in: the packet codec field by field and byte by byte (our own encoder written from
// the layout in docs/ingest.md), every malformed case, the ARKit mapping's sides and rotations,
// and a UDP sender on loopback feeding `serve` through LiveLinkReceiver.

#include <doctest/doctest.h>
#include <unistd.h>

#include <asio.hpp>
#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "net_fixture.hpp"
#include "stream/arkit_mapping.hpp"
#include "stream/livelink.hpp"
#include "stream/livelink_receiver.hpp"
#include "stream/livelink_recording.hpp"
#include "stream/openface.hpp"

using namespace net_fixture;
using namespace facsimile;

namespace {

std::size_t curveIndex(std::string_view name) {
    const auto& names = stream::liveLinkCurveNames();
    for (std::size_t i = 0; i < names.size(); ++i)
        if (names[i] == name) return i;
    FAIL("no Live Link curve " << name);
    return 0;
}

stream::LiveLinkFrame sampleFrame() {
    stream::LiveLinkFrame frame;
    frame.device_id = "0F8B6A2C-1D3E-4F5A-8B9C-0D1E2F3A4B5C";
    frame.subject = "iPhone";
    frame.frame_number = 123456;
    frame.sub_frame = 0.25f;
    frame.rate_numerator = 60;
    frame.rate_denominator = 1;
    return frame;
}

std::uint32_t bigEndianAt(const std::vector<std::uint8_t>& bytes, std::size_t offset) {
    return (std::uint32_t{bytes[offset]} << 24) | (std::uint32_t{bytes[offset + 1]} << 16) |
           (std::uint32_t{bytes[offset + 2]} << 8) | std::uint32_t{bytes[offset + 3]};
}

std::string decodedProblem(const std::vector<std::uint8_t>& bytes) {
    const stream::LiveLinkPacket packet = stream::decodeLiveLink(bytes);
    CHECK(packet.kind == stream::LiveLinkPacket::Kind::Malformed);
    return packet.problem;
}

std::string packetOf(const stream::ArkitMapping& mapping,
                     const std::vector<std::pair<std::string_view, float>>& curves) {
    stream::AuAccumulator aus;
    for (const auto& [name, value] : curves) stream::addCurve(mapping, name, value, aus);
    return facs::formatPacket(aus.expression());
}

}  // namespace

TEST_CASE("live link: every field of a face packet is where the layout puts it, big-endian") {
    stream::LiveLinkFrame frame = sampleFrame();
    frame.curves[0] = 0.5f;     // eyeBlinkLeft
    frame.curves[60] = -0.25f;  // rightEyeRoll
    const std::vector<std::uint8_t> bytes = stream::encodeLiveLink(frame);
    const std::size_t n = frame.device_id.size();
    const std::size_t m = frame.subject.size();
    REQUIRE(bytes.size() == 270 + n + m);
    CHECK(bytes[0] == 6);
    CHECK(bigEndianAt(bytes, 1) == n);
    CHECK(std::string(bytes.begin() + 5, bytes.begin() + 5 + static_cast<long>(n)) ==
          frame.device_id);
    CHECK(bigEndianAt(bytes, 5 + n) == m);
    CHECK(std::string(bytes.begin() + 9 + static_cast<long>(n),
                      bytes.begin() + 9 + static_cast<long>(n + m)) == "iPhone");
    const std::size_t time = 9 + n + m;
    CHECK(bigEndianAt(bytes, time) == 123456u);
    CHECK(bigEndianAt(bytes, time + 4) == 0x3E800000u);  // 0.25f
    CHECK(bigEndianAt(bytes, time + 8) == 60u);
    CHECK(bigEndianAt(bytes, time + 12) == 1u);
    CHECK(bytes[time + 16] == 61);
    CHECK(bigEndianAt(bytes, time + 17) == 0x3F000000u);           // 0.5f, first curve
    CHECK(bigEndianAt(bytes, time + 17 + 60 * 4) == 0xBE800000u);  // -0.25f, last curve

    const stream::LiveLinkPacket packet = stream::decodeLiveLink(bytes);
    REQUIRE(packet.kind == stream::LiveLinkPacket::Kind::Face);
    CHECK(packet.frame.device_id == frame.device_id);
    CHECK(packet.frame.subject == "iPhone");
    CHECK(packet.frame.frame_number == 123456);
    CHECK(packet.frame.sub_frame == 0.25f);
    CHECK(packet.frame.rate_numerator == 60);
    CHECK(packet.frame.rate_denominator == 1);
    CHECK(packet.frame.curves == frame.curves);
}

TEST_CASE("live link: the curve order is UE's, not ARKit's alphabetical or MediaPipe's") {
    CHECK(curveIndex("eyeBlinkLeft") == 0);
    CHECK(curveIndex("eyeBlinkRight") == 7);
    CHECK(curveIndex("jawOpen") == 17);
    CHECK(curveIndex("mouthSmileLeft") == 23);
    CHECK(curveIndex("browInnerUp") == 43);
    CHECK(curveIndex("tongueOut") == 51);
    CHECK(curveIndex("headYaw") == 52);
    CHECK(curveIndex("rightEyeRoll") == 60);
}

TEST_CASE("live link: a header-only datagram is 'no face', with its names") {
    const std::vector<std::uint8_t> bytes = stream::encodeLiveLink(sampleFrame(), false);
    CHECK(bytes.size() == 9 + sampleFrame().device_id.size() + 6);
    const stream::LiveLinkPacket packet = stream::decodeLiveLink(bytes);
    CHECK(packet.kind == stream::LiveLinkPacket::Kind::NoFace);
    CHECK(packet.frame.subject == "iPhone");
}

TEST_CASE("live link: every malformed datagram is refused with its reason") {
    const std::vector<std::uint8_t> good = stream::encodeLiveLink(sampleFrame());
    const std::size_t time = 9 + sampleFrame().device_id.size() + 6;

    CHECK(decodedProblem({}) == "empty datagram");
    std::vector<std::uint8_t> bytes = good;
    bytes[0] = 5;
    CHECK(decodedProblem(bytes) == "packet version 5, not 6");
    bytes = good;
    bytes.resize(good.size() - 1);
    CHECK(decodedProblem(bytes).find("bytes of curves") != std::string::npos);
    bytes = good;
    bytes.push_back(0);
    CHECK(decodedProblem(bytes).find("245 bytes of curves") != std::string::npos);
    bytes = good;
    bytes.resize(time + 5);
    CHECK(decodedProblem(bytes).find("cut short in the frame time") != std::string::npos);
    bytes = good;
    bytes[time + 16] = 52;  // ARKit's count without the rotations
    CHECK(decodedProblem(bytes) == "52 curves, not 61");
    bytes = good;
    bytes[time + 15] = 0;  // denominator 1 -> 0
    CHECK(decodedProblem(bytes) == "frame rate 60/0");
    bytes = good;
    const std::uint32_t nan = std::bit_cast<std::uint32_t>(std::numeric_limits<float>::quiet_NaN());
    for (int i = 0; i < 4; ++i)
        bytes[time + 17 + 17 * 4 + static_cast<std::size_t>(i)] =
            static_cast<std::uint8_t>(nan >> (24 - 8 * i));
    CHECK(decodedProblem(bytes) == "curve 17 (jawOpen) is not a finite number");
    bytes = good;
    bytes[1] = 0x7F;  // device id length far past the end
    CHECK(decodedProblem(bytes).find("the device id is said to be") != std::string::npos);
    bytes = good;
    bytes[1] = 0xFF;  // negative length
    CHECK(decodedProblem(bytes).find("is said to be -") != std::string::npos);
    CHECK(decodedProblem({6, 0, 0}) == "cut short in the device id's length");
    bytes.assign(stream::kLiveLinkMaxDatagram + 1, 6);
    CHECK(decodedProblem(bytes).find("over the 2048-byte limit") != std::string::npos);
}

TEST_CASE("arkit mapping: the shipped table maps sides, both-sided actions and rotations") {
    const stream::ArkitMapping mapping = stream::ArkitMapping::loadShipped();
    // Every Live Link curve has a row, each with its source.
    for (std::string_view name : stream::liveLinkCurveNames()) {
        const stream::ArkitRow* row = mapping.find(name);
        REQUIRE_MESSAGE(row, name);
        CHECK_FALSE(row->source.empty());
    }
    // The subject's own left and right.
    CHECK(packetOf(mapping, {{"eyeBlinkLeft", 1.0f}}) == "{L43}");
    CHECK(packetOf(mapping, {{"mouthSmileRight", 0.5f}}) == "{R12:0.5}");
    // Both sides alike: one bilateral AU; unlike: each side.
    CHECK(packetOf(mapping, {{"mouthSmileLeft", 0.5f}, {"mouthSmileRight", 0.5f}}) == "{12:0.5}");
    CHECK(packetOf(mapping, {{"browDownLeft", 0.3f}, {"browDownRight", 0.6f}}) == "{L4:0.3,R4C}");
    // Several curves on one AU: the largest.
    CHECK(packetOf(mapping, {{"mouthShrugLower", 0.2f}, {"mouthShrugUpper", 0.7f}}) == "{17:0.7}");
    // Gaze: the left eye looking out and the right eye looking in both look to the left.
    CHECK(packetOf(mapping, {{"eyeLookOutLeft", 0.4f}, {"eyeLookInRight", 0.6f}}) == "{61C}");
    CHECK(packetOf(mapping, {{"eyeLookInLeft", 0.4f}}) == "{62B}");
    // Rotations are degrees/180: 20 degrees of yaw is half of the 40 that make a full AU 51 (the
    // rig's range, so the face turns as far as the phone saw), 15 of eye pitch half of 30.
    CHECK(packetOf(mapping, {{"headYaw", 20.0f / 180.0f}}) == "{51:0.5}");
    CHECK(packetOf(mapping, {{"headYaw", -45.0f / 180.0f}}) == "{52}");
    CHECK(packetOf(mapping, {{"headPitch", -40.0f / 180.0f}}) == "{53}");
    CHECK(packetOf(mapping, {{"rightEyePitch", 15.0f / 180.0f}}) == "{64:0.5}");
    // Every rotation row divides by the rig's range for its AUs, as the OpenFace mapping does.
    for (std::string_view name : stream::liveLinkCurveNames()) {
        const stream::ArkitRow* row = mapping.find(name);
        if (!row || row->kind != stream::ArkitRow::Kind::Rotation) continue;
        const std::string curve(name);
        CAPTURE(curve);
        const bool head = row->positive_au >= 51 && row->positive_au <= 58;
        CHECK(row->full_degrees ==
              (head ? stream::kHeadRotationFullDegrees : stream::kEyeRotationFullDegrees));
    }
    // Below the floor, unmapped, unknown: nothing.
    CHECK(packetOf(mapping, {{"jawOpen", 0.04f},
                             {"mouthLeft", 1.0f},
                             {"leftEyeRoll", 0.5f},
                             {"notACurve", 1.0f}}) == "{}");
    CHECK(packetOf(mapping, {{"jawOpen", 0.333f}}) == "{26:0.33}");
}

TEST_CASE("arkit mapping: a bad mapping file is refused naming the row and the field") {
    auto problem = [](const std::string& rows) {
        try {
            stream::ArkitMapping::parse(
                R"({"format": "facsimile.arkit-to-facs", "rows": [)" + rows + "]}", "m.json");
        } catch (const stream::MappingError& error) {
            return std::string(error.what());
        }
        return std::string("accepted");
    };
    CHECK(problem(R"({"arkit": "jawOpen", "au": 26, "side": "both", "source": "x"})") ==
          "accepted");
    CHECK(problem(R"({"arkit": "jawOpen", "au": 3, "side": "both", "source": "x"})") ==
          "m.json: rows[0] (jawOpen): 'au': 3 is not a FACS code");
    CHECK(problem(R"({"arkit": "jawOpen", "au": 26, "side": "up", "source": "x"})") ==
          "m.json: rows[0] (jawOpen): 'side': 'up' is not left, right or both");
    CHECK(problem(R"({"arkit": "jawOpen", "au": 26, "side": "both"})") ==
          "m.json: rows[0] (jawOpen): 'source' is missing");
    CHECK(problem(R"({"arkit": "headYaw", "positive_au": 51, "negative_au": 52,
                      "full_degrees": 0, "source": "x"})") ==
          "m.json: rows[0] (headYaw): 'full_degrees' must be in (0, 180]");
    CHECK(problem(R"({"arkit": "a", "au": null, "source": "x"},
                     {"arkit": "a", "au": null, "source": "x"})") ==
          "m.json: rows[1] (a): the curve 'a' has a row already");
}

TEST_CASE("calibrated filter: AUs the library lacks are dropped, and reported once each") {
    stream::CalibratedFilter filter(std::set<int>{12, 26});
    facs::Expression expression = facs::parseExpression("{12,26:0.5,51,61}");
    CHECK(filter.apply(expression) == std::vector<int>{51, 61});
    CHECK(facs::formatPacket(expression) == "{12,26:0.5}");
    expression = facs::parseExpression("{51A,52}");
    CHECK(filter.apply(expression) == std::vector<int>{52});
    CHECK(expression.empty());
    CHECK(filter.droppedActivations() == 4);
    CHECK(stream::describeDropped({51, 52, 61}, "live link") ==
          "live link: AU 51, 52 and 61 are not calibrated in the AU library in use: dropped "
          "from the stream");
}

namespace {

/// A Live Link Face phone of our own: a UDP socket sending to the receiver on loopback.
class PhoneSender {
  public:
    explicit PhoneSender(int port)
        : socket_(io_, asio::ip::udp::endpoint(asio::ip::udp::v4(), 0)),
          to_(asio::ip::make_address("127.0.0.1"), static_cast<unsigned short>(port)) {}
    void send(const std::vector<std::uint8_t>& bytes) { socket_.send_to(asio::buffer(bytes), to_); }
    int port() const { return socket_.local_endpoint().port(); }

  private:
    asio::io_context io_;
    asio::ip::udp::socket socket_;
    asio::ip::udp::endpoint to_;
};

}  // namespace

TEST_CASE("live link: a phone on loopback drives serve; no face holds, bad datagrams are logged") {
    ServerLog log;
    stream::LiveLinkReceiver receiver({"127.0.0.1", 0}, stream::ArkitMapping::loadShipped(),
                                      stream::CalibratedFilter(std::set<int>{12, 26, 43}),
                                      log.sink());
    receiver.start();
    REQUIRE(receiver.port() > 0);
    auto server_owner = startLiveServer(receiver.feed(), log);
    stream::Server& server = *server_owner;
    auto peer = RawPeer::connect(server.port());
    REQUIRE(eventually([&] { return clientStatus(server, 1).has_value(); }));

    auto phone = std::make_unique<PhoneSender>(receiver.port());
    stream::LiveLinkFrame frame = sampleFrame();
    frame.curves[curveIndex("mouthSmileLeft")] = 0.8f;
    frame.curves[curveIndex("jawOpen")] = 0.5f;
    frame.curves[curveIndex("headYaw")] = 10.0f / 180.0f;  // AU 51: not in this library
    // The client's cursor reads frames that arrive after it opened: wait for it.
    REQUIRE(eventually([&] { return receiver.feed()->cursorsOpened() == 1; }));
    phone->send(stream::encodeLiveLink(frame));
    CHECK(peer->readPacket() == "{L12D,26:0.5}");
    CHECK(log.waitFor("live link: AU 51 is not calibrated in the AU library in use"));
    CHECK(
        log.contains("device '0F8B6A2C-1D3E-4F5A-8B9C-0D1E2F3A4B5C', subject 'iPhone', 60/1 fps"));
    REQUIRE(peer->send("{1}"));
    REQUIRE(eventually([&] { return clientStatus(server, 1)->packets_acknowledged == 1; }));
    const std::size_t sent = 1;

    // No face: counted, nothing sent, the face held.
    const std::uint64_t faces = receiver.counters().faces;
    phone->send(stream::encodeLiveLink(frame, false));
    REQUIRE(eventually([&] { return receiver.counters().no_face == 1; }));
    CHECK(log.waitFor("sees no face: holding the last face"));
    // Malformed datagrams: counted and logged with the sender, never fatal.
    std::vector<std::uint8_t> wrong_version = stream::encodeLiveLink(frame);
    wrong_version[0] = 4;
    phone->send(wrong_version);
    phone->send({6, 0});
    REQUIRE(eventually([&] { return receiver.counters().malformed == 2; }));
    const std::string from = "from 127.0.0.1:" + std::to_string(phone->port());
    CHECK(log.contains(from + " refused: packet version 4, not 6"));
    CHECK(log.contains(from + " refused: cut short in the device id's length"));
    CHECK(receiver.counters().faces == faces);
    CHECK(clientStatus(server, 1)->packets_sent == sent);

    // The phone vanishes; another one (a new address) takes over, and the stream goes on.
    phone.reset();
    PhoneSender second(receiver.port());
    frame.curves[curveIndex("mouthSmileLeft")] = 0.0f;
    frame.curves[curveIndex("eyeBlinkRight")] = 1.0f;
    second.send(stream::encodeLiveLink(frame));
    CHECK(peer->readPacket() == "{26:0.5,R43}");
    CHECK(log.waitFor("live link: face from 127.0.0.1:" + std::to_string(second.port())));
    CHECK(server.running());

    server.stop();
    receiver.stop();
    CHECK(receiver.feed()->finished());
}

TEST_CASE("live link: a port already taken is a clear error") {
    stream::LiveLinkReceiver first({"127.0.0.1", 0}, stream::ArkitMapping::loadShipped(),
                                   stream::CalibratedFilter(), {});
    first.start();
    stream::LiveLinkReceiver second({"127.0.0.1", first.port()},
                                    stream::ArkitMapping::loadShipped(), stream::CalibratedFilter(),
                                    {});
    CHECK_THROWS_WITH_AS(second.start(),
                         doctest::Contains("cannot listen for Live Link Face on udp 127.0.0.1:"),
                         stream::SourceError);
}

TEST_CASE("live link recording: faces at their times, no face held, bad datagrams skipped") {
    stream::LiveLinkFrame frame = sampleFrame();
    std::ostringstream out;
    out << stream::kLiveLinkRecordingMagic;
    frame.curves[curveIndex("jawOpen")] = 0.3f;
    stream::writeLiveLinkRecord(out, 10.0, stream::encodeLiveLink(frame, false));
    stream::writeLiveLinkRecord(out, 10.5, stream::encodeLiveLink(frame));
    stream::writeLiveLinkRecord(out, 10.6, std::vector<std::uint8_t>{5, 0});
    frame.curves[curveIndex("jawOpen")] = 0.6f;
    stream::writeLiveLinkRecord(out, 10.75, stream::encodeLiveLink(frame));
    const std::string bytes = out.str();
    // The record layout: f64 seconds big-endian, u32 length, the datagram.
    const std::size_t first = stream::kLiveLinkRecordingMagic.size();
    CHECK(static_cast<unsigned char>(bytes[first]) == 0x40);  // 10.0 = 0x4024000000000000
    CHECK(static_cast<unsigned char>(bytes[first + 1]) == 0x24);
    CHECK(bytes[first + 11] == static_cast<char>(stream::encodeLiveLink(frame, false).size()));

    std::istringstream in(bytes);
    stream::CalibratedFilter filter;
    ServerLog log;
    const stream::StreamSource source = stream::parseLiveLinkRecording(
        in, "take.llrec", stream::ArkitMapping::loadShipped(), filter, log.sink());
    REQUIRE(source.frames.size() == 2);
    CHECK(source.frames[0].packet == "{26:0.3}");
    CHECK(source.frames[0].seconds == 0.0);
    CHECK(source.frames[1].packet == "{26C}");
    CHECK(source.frames[1].seconds == doctest::Approx(0.25));
    CHECK(source.neutral_frames == 1);
    CHECK(log.contains("take.llrec: record 3: datagram skipped: packet version 5, not 6"));

    auto problem = [&](const std::string& text) {
        std::istringstream input(text);
        try {
            stream::parseLiveLinkRecording(input, "r", stream::ArkitMapping::loadShipped(), filter,
                                           {});
        } catch (const stream::SourceError& error) {
            return std::string(error.what());
        }
        return std::string("accepted");
    };
    CHECK(problem("hello").find("r: not a Live Link recording") == 0);
    CHECK(problem(bytes.substr(0, bytes.size() - 3)) == "r: record 4: cut short");
    CHECK(problem(bytes.substr(0, first + 5)) == "r: record 1 is cut short");
    std::ostringstream backwards;
    backwards << stream::kLiveLinkRecordingMagic;
    stream::writeLiveLinkRecord(backwards, 2.0, stream::encodeLiveLink(frame));
    stream::writeLiveLinkRecord(backwards, 1.0, stream::encodeLiveLink(frame));
    CHECK(problem(backwards.str()) == "r: record 2: its time is not finite or goes back");
    CHECK(problem(std::string(stream::kLiveLinkRecordingMagic)) == "r: no face in the recording");
}

TEST_CASE("live link: --record writes every datagram as it arrives, to be served again") {
    const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                       ("facsimile-test-" + std::to_string(::getpid()) + ".llrec");
    {
        stream::LiveLinkReceiver receiver({"127.0.0.1", 0}, stream::ArkitMapping::loadShipped(),
                                          stream::CalibratedFilter(), {});
        receiver.recordTo(path);
        receiver.start();
        PhoneSender phone(receiver.port());
        stream::LiveLinkFrame frame = sampleFrame();
        frame.curves[curveIndex("cheekPuff")] = 1.0f;
        phone.send(stream::encodeLiveLink(frame));
        phone.send({9});
        phone.send(stream::encodeLiveLink(frame, false));
        REQUIRE(eventually([&] { return receiver.counters().received == 3; }));
        receiver.stop();
    }
    std::ifstream file(path, std::ios::binary);
    stream::CalibratedFilter filter;
    const stream::StreamSource source = stream::parseLiveLinkRecording(
        file, path.string(), stream::ArkitMapping::loadShipped(), filter, {});
    REQUIRE(source.frames.size() == 1);
    CHECK(source.frames[0].packet == "{34}");
    CHECK(source.neutral_frames == 1);
    std::filesystem::remove(path);
}
