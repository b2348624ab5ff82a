// The wire protocol: control packets, the paper's packet bytes, and packet reassembly from
// arbitrary chunks with garbage, oversized and unterminated packets.

#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include "facs/notation.hpp"
#include "stream/protocol.hpp"
#include "stream/source.hpp"

using namespace facsimile;
using stream::ControlCode;
using stream::PacketAssembler;
using stream::Sender;
using stream::WireError;
using stream::WireEvent;

namespace {

/// A comparable summary of an event: kind, bytes, and its packet text, code or error kind.
std::string describe(const WireEvent& event) {
    switch (event.kind) {
        case WireEvent::Kind::Data:
            return "data " + facs::formatPacket(event.expression) + " " +
                   std::to_string(event.bytes);
        case WireEvent::Kind::Control:
            return "control " + std::to_string(static_cast<int>(event.code)) + " " +
                   std::to_string(event.bytes);
        case WireEvent::Kind::Error:
            return "error " + std::string(stream::wireErrorName(event.error)) + " " +
                   std::to_string(event.bytes);
        case WireEvent::Kind::Extension:
            return "extension " + event.text + " " + std::to_string(event.bytes);
    }
    return "?";
}

std::vector<std::string> describeAll(const std::vector<WireEvent>& events) {
    std::vector<std::string> out;
    for (const WireEvent& event : events) out.push_back(describe(event));
    return out;
}

std::vector<std::string> assembleWhole(Sender sender, const std::string& bytes) {
    PacketAssembler assembler(sender);
    std::vector<WireEvent> events = assembler.feed(bytes);
    assembler.finish(events);
    return describeAll(events);
}

std::vector<std::string> assembleInChunks(Sender sender, const std::string& bytes,
                                          std::mt19937& random) {
    PacketAssembler assembler(sender);
    std::vector<WireEvent> events;
    std::uniform_int_distribution<std::size_t> chunk(1, 17);
    for (std::size_t at = 0; at < bytes.size();) {
        const std::size_t n = std::min(chunk(random), bytes.size() - at);
        assembler.feed(std::string_view(bytes).substr(at, n), events);
        at += n;
    }
    assembler.finish(events);
    return describeAll(events);
}

}  // namespace

TEST_CASE("control packets are the paper's constants") {
    CHECK(stream::controlPacket(ControlCode::Ack) == "{1}");
    CHECK(stream::controlPacket(ControlCode::Pause) == "{-1}");
    CHECK(stream::controlPacket(ControlCode::EndOfTransmission) == "{-2}");
    CHECK(stream::controlPacket(ControlCode::Resume) == "{-3}");
    CHECK(stream::controlPacket(ControlCode::Stop) == "{-4}");
}

TEST_CASE("the six basic expressions cost the bytes of Table 5") {
    // Table 4's transmitted AU sets, written as a script in FACS notation.
    const std::string script =
        "# the six basic expressions\n"
        "1+2+5+15+16+20+26   # surprise\n"
        "1+2+4+5+15+20+26\n"
        "\n"
        "2+4+9+15+17\n"
        "2+4+7+9+10+20+26\n"
        "1+6+12+14\n"
        "1+4+15+23\n";
    const stream::StreamSource source = stream::parseScript(script, "six.txt", nullptr);
    REQUIRE(source.frames.size() == 6);
    const std::vector<std::string> expected = {"{1,2,5,15,16,20,26}", "{1,2,4,5,15,20,26}",
                                               "{2,4,9,15,17}",       "{2,4,7,9,10,20,26}",
                                               "{1,6,12,14}",         "{1,4,15,23}"};
    const std::vector<std::size_t> table5_bytes = {19, 18, 13, 18, 11, 11};
    for (std::size_t i = 0; i < 6; ++i) {
        CHECK(source.frames[i].packet == expected[i]);
        CHECK(source.frames[i].packet.size() == table5_bytes[i]);
    }
    CHECK(source.frames[0].line == 2);
    CHECK(source.frames[2].line == 5);
}

TEST_CASE("packets from a server become data and end-of-transmission events") {
    PacketAssembler assembler(Sender::Server);
    const auto events = assembler.feed("{1,6,12,14}{6C,12D} { 12 : 0.75 , L14 }\n{}{-2}");
    REQUIRE(events.size() == 5);
    CHECK(events[0].kind == WireEvent::Kind::Data);
    CHECK(events[0].bytes == 11);
    CHECK(events[0].text == "{1,6,12,14}");
    CHECK(events[0].expression.units.size() == 4);
    CHECK(events[1].expression.find(6)->intensity == doctest::Approx(0.6));
    CHECK(events[2].expression.find(12)->intensity == doctest::Approx(0.75));
    CHECK(events[2].expression.find(14, facs::Side::Left) != nullptr);
    CHECK(events[2].bytes == std::string("{ 12 : 0.75 , L14 }").size());
    CHECK(events[3].kind == WireEvent::Kind::Data);
    CHECK(events[3].expression.empty());  // the neutral face
    CHECK(events[4].kind == WireEvent::Kind::Control);
    CHECK(events[4].code == ControlCode::EndOfTransmission);
    CHECK(assembler.finish().empty());
}

TEST_CASE("{1} is AU 1 from a server and an acknowledgement from a client") {
    const auto from_server = PacketAssembler(Sender::Server).feed("{1}");
    REQUIRE(from_server.size() == 1);
    CHECK(from_server[0].kind == WireEvent::Kind::Data);
    CHECK(from_server[0].isPacket());

    const auto from_client = PacketAssembler(Sender::Client).feed("{1}{-1}{ -3 }{-4}");
    REQUIRE(from_client.size() == 4);
    CHECK(from_client[0].code == ControlCode::Ack);
    CHECK(from_client[1].code == ControlCode::Pause);
    CHECK(from_client[2].code == ControlCode::Resume);
    CHECK(from_client[3].code == ControlCode::Stop);
    CHECK_FALSE(from_client[0].isPacket());
}

TEST_CASE("codes a side never sends are errors that name the code") {
    auto server = PacketAssembler(Sender::Server).feed("{-7}");
    REQUIRE(server.size() == 1);
    CHECK(server[0].error == WireError::UnexpectedCode);
    CHECK(server[0].reason.find("-7") != std::string::npos);

    auto client = PacketAssembler(Sender::Client).feed("{-2}{5}{1,2}");
    REQUIRE(client.size() == 3);
    CHECK(client[0].error == WireError::UnexpectedCode);
    CHECK(client[0].reason.find("server's") != std::string::npos);
    CHECK(client[1].error == WireError::UnexpectedCode);
    CHECK(client[2].error == WireError::BadPacket);
}

TEST_CASE("an AU that is not a FACS code rejects its packet and the stream goes on") {
    PacketAssembler assembler(Sender::Server);
    const auto events = assembler.feed("{1,99}{3}{5}");
    REQUIRE(events.size() == 3);
    CHECK(events[0].kind == WireEvent::Kind::Error);
    CHECK(events[0].error == WireError::BadPacket);
    CHECK(events[0].reason.find("AU 99 is not a FACS code") != std::string::npos);
    CHECK(events[0].reason.find("{1,99}") != std::string::npos);
    CHECK(events[0].isPacket());
    CHECK(events[1].error == WireError::BadPacket);  // 3 was never assigned
    CHECK(events[2].kind == WireEvent::Kind::Data);
}

TEST_CASE("stray bytes are reported once per run, with a preview") {
    PacketAssembler assembler(Sender::Server);
    auto events = assembler.feed("hello world{1}  \n junk\n{2} trailing");
    assembler.finish(events);
    REQUIRE(events.size() == 5);
    CHECK(events[0].error == WireError::StrayBytes);
    CHECK(events[0].bytes == 10);  // whitespace is not counted
    CHECK(events[0].reason.find("'hello world'") != std::string::npos);
    CHECK_FALSE(events[0].isPacket());
    CHECK(events[1].kind == WireEvent::Kind::Data);
    CHECK(events[2].error == WireError::StrayBytes);
    CHECK(events[2].reason.find("'junk'") != std::string::npos);
    CHECK(events[3].kind == WireEvent::Kind::Data);
    CHECK(events[4].error == WireError::StrayBytes);
    CHECK(events[4].bytes == 8);
}

TEST_CASE("a packet over 1 KiB is skipped whole, with bounded memory") {
    PacketAssembler assembler(Sender::Server);
    std::string huge = "{";
    for (int i = 0; i < 100000; ++i) huge += "1,";
    huge += "1}";
    auto events = assembler.feed(huge + "{5}");
    REQUIRE(events.size() == 2);
    CHECK(events[0].error == WireError::Oversized);
    CHECK(events[0].bytes == huge.size());
    CHECK(events[0].text.size() < 64);
    CHECK(events[0].reason.find("1024-byte limit") != std::string::npos);
    CHECK(events[0].isPacket());
    CHECK(events[1].kind == WireEvent::Kind::Data);

    // Exactly at the limit is still a packet.
    std::string at_limit = "{1";
    while (at_limit.size() < stream::kMaxPacketBytes - 1) at_limit += ' ';
    at_limit += '}';
    REQUIRE(at_limit.size() == stream::kMaxPacketBytes);
    auto fits = PacketAssembler(Sender::Server).feed(at_limit);
    REQUIRE(fits.size() == 1);
    CHECK(fits[0].kind == WireEvent::Kind::Data);
    auto over = PacketAssembler(Sender::Server)
                    .feed(" " + at_limit.substr(0, 1) + " " + at_limit.substr(1));
    REQUIRE(over.size() == 1);
    CHECK(over[0].error == WireError::Oversized);
}

TEST_CASE("a packet never closed is reported when the next one opens or the stream ends") {
    PacketAssembler assembler(Sender::Server);
    auto events = assembler.feed("{1,2{6}{12");
    REQUIRE(events.size() == 2);
    CHECK(events[0].error == WireError::Unterminated);
    CHECK(events[0].reason.find("'{1,2'") != std::string::npos);
    CHECK(events[1].kind == WireEvent::Kind::Data);
    CHECK(assembler.insidePacket());
    assembler.finish(events);
    REQUIRE(events.size() == 3);
    CHECK(events[2].error == WireError::Unterminated);
    CHECK(events[2].reason.find("ended inside") != std::string::npos);
    CHECK_FALSE(assembler.insidePacket());
}

TEST_CASE("any chunking of a stream gives the same events") {
    std::string oversized = "{";
    for (int i = 0; i < 700; ++i) oversized += "2,";
    oversized += "2}";
    const std::string stream_bytes = "{1,6,12,14} {6C,12D}\n{12:0.75,L14}garbage{1,99}" +
                                     oversized + "{1,2{5} \t{}\nmore junk\n{ 26 }{-2}{-9}{4";
    const std::vector<std::string> whole = assembleWhole(Sender::Server, stream_bytes);
    CHECK(whole.size() == 14);
    std::mt19937 random(20160227);
    for (int trial = 0; trial < 200; ++trial) {
        CAPTURE(trial);
        REQUIRE(assembleInChunks(Sender::Server, stream_bytes, random) == whole);
    }
    const std::string client_bytes = "{1}{1} {-1}\n{-3}oops{-4}{1";
    const std::vector<std::string> client_whole = assembleWhole(Sender::Client, client_bytes);
    CHECK(client_whole.size() == 7);
    for (int trial = 0; trial < 50; ++trial)
        REQUIRE(assembleInChunks(Sender::Client, client_bytes, random) == client_whole);
}

TEST_CASE("random bytes never crash the assembler and every event is bounded") {
    std::mt19937 random(4416);
    std::uniform_int_distribution<int> byte(0, 255);
    std::uniform_int_distribution<int> brace(0, 20);
    for (int trial = 0; trial < 20; ++trial) {
        std::string noise;
        for (int i = 0; i < 20000; ++i) {
            const int pick = brace(random);
            noise += pick == 0 ? '{' : pick == 1 ? '}' : static_cast<char>(byte(random));
        }
        for (Sender sender : {Sender::Server, Sender::Client}) {
            PacketAssembler assembler(sender);
            auto events = assembler.feed(noise);
            assembler.finish(events);
            std::size_t bytes = 0;
            std::size_t longest_text = 0;
            std::size_t longest_reason = 0;
            for (const WireEvent& event : events) {
                longest_text = std::max(longest_text, event.text.size());
                longest_reason = std::max(longest_reason, event.reason.size());
                bytes += event.bytes;
            }
            CHECK_FALSE(events.empty());
            CHECK(longest_text <= stream::kMaxPacketBytes);
            CHECK(longest_reason < 400);
            CHECK(bytes <= noise.size());
        }
    }
}

TEST_CASE("printable escapes control bytes and cuts long text") {
    CHECK(stream::printable("a\nb\x01") == "a\\nb\\x01");
    CHECK(stream::printable(std::string(100, 'x'), 10) == "xxxxxxxxxx...");
}

TEST_CASE("server addresses: [HOST:]PORT") {
    CHECK(stream::parseHostPort("9999").host == "127.0.0.1");
    CHECK(stream::parseHostPort("9999").port == 9999);
    CHECK(stream::parseHostPort("localhost:1234").host == "localhost");
    CHECK(stream::parseHostPort("[::1]:80").host == "::1");
    CHECK(stream::parseHostPort("[::1]:80").port == 80);
    CHECK_THROWS_WITH_AS(stream::parseHostPort("70000"), doctest::Contains("outside 1..65535"),
                         std::invalid_argument);
    CHECK_THROWS_WITH_AS(stream::parseHostPort("host:"), doctest::Contains("no port"),
                         std::invalid_argument);
    CHECK_THROWS_WITH_AS(stream::parseHostPort("host:abc"), doctest::Contains("not a number"),
                         std::invalid_argument);
    CHECK_THROWS_WITH_AS(stream::parseHostPort("::1:80"), doctest::Contains("brackets"),
                         std::invalid_argument);
    CHECK(stream::formatHostPort("::1", 80) == "[::1]:80");
    CHECK(stream::formatHostPort("127.0.0.1", 9999) == "127.0.0.1:9999");
}
