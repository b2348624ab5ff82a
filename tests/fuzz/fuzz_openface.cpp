// The OpenFace 2.x CSV reader. A clip that loads is one the server can serve: every packet is
// valid on the wire and within the size limit, and the schedule is finite and never goes back.

#include <cmath>
#include <sstream>
#include <string>

#include "fuzz_support.hpp"
#include "stream/protocol.hpp"
#include "stream/source.hpp"

using namespace facsimile;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    std::istringstream input{std::string(fuzz::asText(data, size))};
    stream::StreamSource source;
    try {
        source = stream::parseOpenFaceCsv(input, "fuzz.csv");
    } catch (const stream::SourceError& error) {
        FUZZ_CHECK(std::string_view(error.what()).substr(0, 9) == "fuzz.csv:");
        return 0;
    }
    FUZZ_CHECK(!source.frames.empty());
    FUZZ_CHECK(source.timed);
    double previous = 0.0;
    for (const stream::SourceFrame& frame : source.frames) {
        FUZZ_CHECK(std::isfinite(frame.seconds));
        FUZZ_CHECK(frame.seconds >= previous);
        FUZZ_CHECK(frame.seconds <= stream::kMaxSourceSeconds);
        previous = frame.seconds;
        FUZZ_CHECK(frame.packet.size() <= stream::kMaxPacketBytes);
        stream::PacketAssembler assembler(stream::Sender::Server);
        const std::vector<stream::WireEvent> events = assembler.feed(frame.packet);
        FUZZ_CHECK(events.size() == 1 && events[0].kind == stream::WireEvent::Kind::Data);
    }
    FUZZ_CHECK(std::isfinite(source.durationSeconds()));
    FUZZ_CHECK(!source.describe().empty());
    return 0;
}
