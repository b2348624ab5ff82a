#include "stream/livelink_recording.hpp"

#include <bit>
#include <cmath>
#include <optional>
#include <vector>

#include "stream/livelink.hpp"
#include "stream/tracker_receiver.hpp"

namespace facsimile::stream {
namespace {

bool readBigEndian32(std::istream& input, std::uint32_t& value) {
    unsigned char bytes[4];
    if (!input.read(reinterpret_cast<char*>(bytes), 4)) return false;
    value = (std::uint32_t{bytes[0]} << 24) | (std::uint32_t{bytes[1]} << 16) |
            (std::uint32_t{bytes[2]} << 8) | std::uint32_t{bytes[3]};
    return true;
}

}  // namespace

bool isLiveLinkRecording(std::string_view first_bytes) {
    return first_bytes.substr(0, kLiveLinkRecordingMagic.size()) == kLiveLinkRecordingMagic;
}

StreamSource parseLiveLinkRecording(std::istream& input, const std::string& origin,
                                    const ArkitMapping& mapping, CalibratedFilter& filter,
                                    const IngestLog& log) {
    std::string magic(kLiveLinkRecordingMagic.size(), '\0');
    if (!input.read(magic.data(), static_cast<std::streamsize>(magic.size())) ||
        !isLiveLinkRecording(magic))
        throw SourceError(
            origin + ": not a Live Link recording (it does not start with \"" +
            std::string(kLiveLinkRecordingMagic.substr(0, kLiveLinkRecordingMagic.size() - 1)) +
            "\")");
    StreamSource source;
    source.origin = origin;
    source.timed = true;
    std::optional<double> first_face;
    double previous = 0.0;
    std::uint64_t malformed = 0;
    std::vector<std::uint8_t> datagram;
    for (int record = 1;; ++record) {
        std::uint32_t high = 0;
        if (!readBigEndian32(input, high)) {
            if (input.gcount() != 0)
                throw SourceError(origin + ": record " + std::to_string(record) + " is cut short");
            break;
        }
        std::uint32_t low = 0;
        std::uint32_t length = 0;
        if (!readBigEndian32(input, low) || !readBigEndian32(input, length))
            throw SourceError(origin + ": record " + std::to_string(record) + " is cut short");
        const double seconds = std::bit_cast<double>((std::uint64_t{high} << 32) | low);
        const std::string where = origin + ": record " + std::to_string(record) + ": ";
        if (!std::isfinite(seconds) || seconds < previous)
            throw SourceError(where + "its time is not finite or goes back");
        if (length > 65536)
            throw SourceError(where + "a datagram of " + std::to_string(length) +
                              " bytes, more than UDP carries");
        previous = seconds;
        datagram.resize(length);
        if (!input.read(reinterpret_cast<char*>(datagram.data()), length))
            throw SourceError(where + "cut short");
        const LiveLinkPacket packet = decodeLiveLink(datagram);
        if (packet.kind == LiveLinkPacket::Kind::Malformed) {
            if (++malformed <= kMaxLoggedTrackerProblems && log)
                log(where + "datagram skipped: " + packet.problem);
            continue;
        }
        if (packet.kind == LiveLinkPacket::Kind::NoFace) {
            ++source.neutral_frames;
            continue;
        }
        if (!first_face) first_face = seconds;
        if (seconds - *first_face > kMaxSourceSeconds)
            throw SourceError(where + "more than " + std::to_string(kMaxSourceSeconds) +
                              " s after the first face");
        AuAccumulator aus;
        for (std::size_t i = 0; i < kLiveLinkCurveCount; ++i)
            addCurve(mapping, liveLinkCurveNames()[i], packet.frame.curves[i], aus);
        SourceFrame frame;
        frame.packet = ingestPacket(aus.expression(), filter, log, origin);
        frame.seconds = seconds - *first_face;
        frame.line = record;
        source.frames.push_back(std::move(frame));
    }
    if (malformed > kMaxLoggedTrackerProblems && log)
        log(origin + ": " + std::to_string(malformed) + " malformed datagrams skipped in all");
    if (source.frames.empty()) throw SourceError(origin + ": no face in the recording");
    return source;
}

}  // namespace facsimile::stream
