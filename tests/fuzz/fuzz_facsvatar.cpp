// The FACSvatar message decoder. The input is cut into frames at each 0x00 byte (so the fuzzer
// reaches every frame count); a message is a face, low confidence or the end, or refused with a
// reason, and a face's AU set is a packet valid on the wire that our encoder writes back the
// same.

#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "stream/facsvatar.hpp"
#include "stream/protocol.hpp"

using namespace facsimile;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::vector<std::string> frames(1);
    for (char c : fuzz::asText(data, size)) {
        if (c == '\0')
            frames.emplace_back();
        else
            frames.back().push_back(c);
    }
    stream::FacsvatarMessage message;
    try {
        message = stream::decodeFacsvatar(frames);
    } catch (const stream::FacsvatarError& error) {
        FUZZ_CHECK(std::string_view(error.what()).size() > 0);
        return 0;
    }
    if (message.kind != stream::FacsvatarMessage::Kind::Face) return 0;
    const std::string wire = facs::formatPacket(message.expression);
    FUZZ_CHECK(wire.size() <= stream::kMaxPacketBytes);
    stream::PacketAssembler assembler(stream::Sender::Server);
    const std::vector<stream::WireEvent> events = assembler.feed(wire);
    FUZZ_CHECK(events.size() == 1 && events[0].kind == stream::WireEvent::Kind::Data);
    std::set<int> keys;
    for (const facs::AuActivation& unit : message.expression.units) keys.insert(unit.au);
    const auto again = stream::encodeFacsvatar("t", 1, 0, 0.0, message.expression, keys);
    FUZZ_CHECK(stream::decodeFacsvatar(again).expression == message.expression);
    return 0;
}
