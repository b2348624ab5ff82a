// The stream script reader: one expression a line, notation or a name. Input: the first byte
// decides whether names (the shipped data/expressions.json) are available; the rest is the
// script. A script that loads sends only valid packets within the size limit.

#include <filesystem>
#include <string>

#include "facs/expressions.hpp"
#include "fuzz_support.hpp"
#include "stream/protocol.hpp"
#include "stream/source.hpp"

using namespace facsimile;

namespace {

const facs::ExpressionSet& names() {
    static const facs::ExpressionSet set =
        facs::ExpressionSet::load(std::filesystem::path(fuzz::kDataDir) / "expressions.json");
    return set;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size == 0) return 0;
    const facs::ExpressionSet* set = (data[0] & 1) ? &names() : nullptr;
    stream::StreamSource source;
    try {
        source = stream::parseScript(fuzz::asText(data + 1, size - 1), "fuzz.txt", set);
    } catch (const stream::SourceError& error) {
        FUZZ_CHECK(std::string_view(error.what()).substr(0, 9) == "fuzz.txt:");
        return 0;
    }
    FUZZ_CHECK(!source.frames.empty());
    int previous_line = 0;
    for (const stream::SourceFrame& frame : source.frames) {
        FUZZ_CHECK(frame.line > previous_line);
        previous_line = frame.line;
        FUZZ_CHECK(frame.packet.size() <= stream::kMaxPacketBytes);
        stream::PacketAssembler assembler(stream::Sender::Server);
        const std::vector<stream::WireEvent> events = assembler.feed(frame.packet);
        FUZZ_CHECK(events.size() == 1 && events[0].kind == stream::WireEvent::Kind::Data);
        FUZZ_CHECK(facs::formatPacket(events[0].expression) == frame.packet);
    }
    return 0;
}
