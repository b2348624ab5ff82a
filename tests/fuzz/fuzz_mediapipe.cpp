// The MediaPipe blendshape line decoder and the mapping after it: a line is a frame or refused
// with a reason, and a frame maps to a packet that is valid on the wire.

#include <string>
#include <vector>

#include "fuzz_support.hpp"
#include "stream/arkit_mapping.hpp"
#include "stream/mediapipe.hpp"
#include "stream/protocol.hpp"

using namespace facsimile;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const stream::ArkitMapping mapping =
        stream::ArkitMapping::load(std::string(fuzz::kDataDir) + "/mappings/arkit_to_facs.json");
    stream::MediaPipeFrame frame;
    try {
        frame = stream::decodeMediaPipeLine(fuzz::asText(data, size));
    } catch (const stream::MediaPipeError& error) {
        FUZZ_CHECK(std::string_view(error.what()).size() > 0);
        return 0;
    }
    FUZZ_CHECK(frame.timestamp_ms >= 0.0);
    FUZZ_CHECK(!frame.face || frame.scores.size() == stream::kMediaPipeBlendshapeCount);
    const std::string wire = facs::formatPacket(stream::mediaPipeExpression(frame, mapping));
    FUZZ_CHECK(wire.size() <= stream::kMaxPacketBytes);
    stream::PacketAssembler assembler(stream::Sender::Server);
    const std::vector<stream::WireEvent> events = assembler.feed(wire);
    FUZZ_CHECK(events.size() == 1 && events[0].kind == stream::WireEvent::Kind::Data);
    return 0;
}
