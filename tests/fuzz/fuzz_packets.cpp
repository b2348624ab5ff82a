// The wire: PacketAssembler reassembly and the token parser behind it, from either side.
// Input: the first byte picks the sender and seeds the chunking; the rest is the byte stream.
// Checks that any chunking gives the same events, that memory stays bounded, that every data
// packet reads back from its canonical text and that the byte counts add up; then runs a
// server's packets through the extension decoder as the player would.

#include <chrono>
#include <optional>
#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "stream/encoding.hpp"
#include "stream/protocol.hpp"

using namespace facsimile;
using stream::PacketAssembler;
using stream::WireEvent;

namespace {

bool sameEvent(const WireEvent& a, const WireEvent& b) {
    return a.kind == b.kind && a.bytes == b.bytes && a.text == b.text &&
           a.expression == b.expression && a.code == b.code && a.error == b.error &&
           a.reason == b.reason;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size == 0) return 0;
    const stream::Sender sender = (data[0] & 1) ? stream::Sender::Server : stream::Sender::Client;
    const std::string_view bytes = fuzz::asText(data + 1, size - 1);

    PacketAssembler whole(sender);
    std::vector<WireEvent> expected = whole.feed(bytes);
    whole.finish(expected);
    FUZZ_CHECK(!whole.insidePacket());

    // The same bytes in chunks of 1..8 bytes, sizes drawn from a generator seeded by byte 0.
    PacketAssembler chunked(sender);
    std::vector<WireEvent> events;
    std::uint32_t state = data[0] * 2654435761u + 1;
    for (std::size_t at = 0; at < bytes.size();) {
        state = state * 1664525u + 1013904223u;
        const std::size_t length = 1 + (state >> 29);
        chunked.feed(bytes.substr(at, length), events);
        at += length;
    }
    chunked.finish(events);
    FUZZ_CHECK(events.size() == expected.size());
    for (std::size_t i = 0; i < events.size(); ++i) FUZZ_CHECK(sameEvent(events[i], expected[i]));

    std::size_t accounted = 0;
    for (const WireEvent& event : expected) {
        accounted += event.bytes;
        FUZZ_CHECK(event.bytes > 0);
        if (event.kind == WireEvent::Kind::Error) {
            FUZZ_CHECK(!event.reason.empty());
            FUZZ_CHECK(event.text.size() <= 64);  // a bounded preview, whatever the input
            continue;
        }
        FUZZ_CHECK(event.bytes <= stream::kMaxPacketBytes);
        FUZZ_CHECK(event.text.size() == event.bytes);
        if (event.kind == WireEvent::Kind::Data) {
            FUZZ_CHECK(sender == stream::Sender::Server);
            const std::string canonical = facs::formatPacket(event.expression);
            FUZZ_CHECK(facs::parseExpression(canonical) == event.expression);
        }
    }
    FUZZ_CHECK(accounted <= bytes.size());

    // What the player does with a server's packets: paper packets, accepts and timed frames
    // through the extension decoder, which must refuse bad sequences with DecodeError only.
    if (sender == stream::Sender::Server) {
        stream::StreamDecoder decoder(std::chrono::milliseconds(250));
        for (const WireEvent& event : expected) {
            try {
                std::optional<stream::StreamDecoder::KeyFrame> key;
                if (event.kind == WireEvent::Kind::Data) key = decoder.paper(event.expression);
                if (event.kind == WireEvent::Kind::Extension &&
                    event.extension.type == stream::ExtensionPacket::Type::Accept)
                    decoder.accept(event.extension);
                if (event.kind == WireEvent::Kind::Extension &&
                    event.extension.type == stream::ExtensionPacket::Type::Timed)
                    key = decoder.timed(event.extension);
                if (key) {
                    FUZZ_CHECK(key->duration >= stream::Clock::duration::zero());
                    for (const facs::AuActivation& unit : key->aus)
                        FUZZ_CHECK(unit.intensity >= 0.0f && unit.intensity <= 1.0f);
                }
            } catch (const stream::DecodeError&) {
            }
        }
    }

    try {
        const stream::HostPort address = stream::parseHostPort(bytes);
        FUZZ_CHECK(address.port >= 1 && address.port <= 65535);
        FUZZ_CHECK(!address.host.empty());
        (void)stream::formatHostPort(address.host, address.port);
    } catch (const std::invalid_argument&) {
    }
    return 0;
}
