// The Live Link Face datagram decoder, and the ARKit mapping after it. Whatever the bytes, a
// datagram is a face, "no face" or refused with a reason; a face re-encodes to the same bytes
// and maps to a packet that is valid on the wire.

#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "stream/arkit_mapping.hpp"
#include "stream/livelink.hpp"
#include "stream/protocol.hpp"

using namespace facsimile;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const stream::ArkitMapping mapping =
        stream::ArkitMapping::load(std::string(fuzz::kDataDir) + "/mappings/arkit_to_facs.json");
    const std::span<const std::uint8_t> bytes(data, size);
    const stream::LiveLinkPacket packet = stream::decodeLiveLink(bytes);
    switch (packet.kind) {
        case stream::LiveLinkPacket::Kind::Malformed:
            FUZZ_CHECK(!packet.problem.empty());
            return 0;
        case stream::LiveLinkPacket::Kind::NoFace:
            FUZZ_CHECK(stream::encodeLiveLink(packet.frame, false) ==
                       std::vector<std::uint8_t>(bytes.begin(), bytes.end()));
            return 0;
        case stream::LiveLinkPacket::Kind::Face:
            break;
    }
    FUZZ_CHECK(stream::encodeLiveLink(packet.frame) ==
               std::vector<std::uint8_t>(bytes.begin(), bytes.end()));
    stream::AuAccumulator aus;
    for (std::size_t i = 0; i < stream::kLiveLinkCurveCount; ++i)
        stream::addCurve(mapping, stream::liveLinkCurveNames()[i], packet.frame.curves[i], aus);
    const std::string wire = facs::formatPacket(aus.expression());
    FUZZ_CHECK(wire.size() <= stream::kMaxPacketBytes);
    stream::PacketAssembler assembler(stream::Sender::Server);
    const std::vector<stream::WireEvent> events = assembler.feed(wire);
    FUZZ_CHECK(events.size() == 1 && events[0].kind == stream::WireEvent::Kind::Data);
    return 0;
}
