#include "stream/ingest_source.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "stream/facsvatar.hpp"
#include "stream/facsvatar_receiver.hpp"
#include "stream/livelink.hpp"
#include "stream/livelink_receiver.hpp"
#include "stream/mediapipe.hpp"
#include "stream/mediapipe_receiver.hpp"
#include "stream/source.hpp"

namespace facsimile::stream {
namespace {

constexpr std::string_view kSchemeSeparator = "://";

ArkitMapping loadMapping(const IngestOptions& options) {
    return options.mapping.empty() ? ArkitMapping::loadShipped()
                                   : ArkitMapping::load(options.mapping);
}

}  // namespace

HostPort parseAddress(std::string_view text, std::string_view default_host, int default_port) {
    std::string address(text);
    if (address.empty()) address = std::to_string(default_port);
    const bool only_digits = address.find_first_not_of("0123456789") == std::string::npos;
    if (!only_digits && address.find(':') == std::string::npos)
        address += ":" + std::to_string(default_port);
    return parseHostPort(address, default_host);
}

namespace {

/// The address in a source URL; a bad one is a SourceError naming the whole text.
HostPort parseListenAddress(std::string_view text, std::string_view rest,
                            std::string_view default_host, int default_port) {
    try {
        return parseAddress(rest, default_host, default_port);
    } catch (const std::invalid_argument& error) {
        throw SourceError("'" + std::string(text) + "': " + error.what());
    }
}

}  // namespace

bool isIngestSource(std::string_view text) {
    return text == "-" || text.find(kSchemeSeparator) != std::string_view::npos ||
           (text.size() > 6 && text.substr(text.size() - 6) == ".jsonl");
}

OpenedSource openSource(std::string_view text, const IngestOptions& options, IngestLog log) {
    OpenedSource opened;
    if (const std::size_t separator = text.find(kSchemeSeparator);
        separator != std::string_view::npos) {
        const std::string_view scheme = text.substr(0, separator);
        const std::string_view rest = text.substr(separator + kSchemeSeparator.size());
        if (scheme == "livelink") {
            auto receiver = std::make_unique<LiveLinkReceiver>(
                parseListenAddress(text, rest, "0.0.0.0", kLiveLinkDefaultPort),
                loadMapping(options), CalibratedFilter(options.calibrated), std::move(log));
            receiver->start();
            opened.source = receiver->feed();
            opened.summary = receiver->describe() + ", live";
            opened.receiver = std::move(receiver);
            return opened;
        }
        if (scheme == "facsvatar") {
            // facsvatar://HOST:PORT[/TOPIC]
            const std::size_t slash = rest.find('/');
            const std::string topic(slash == std::string_view::npos ? std::string_view()
                                                                    : rest.substr(slash + 1));
            const HostPort address =
                parseListenAddress(text, rest.substr(0, slash), "127.0.0.1", kFacsvatarAuPort);
            auto receiver = std::make_unique<FacsvatarReceiver>(
                "tcp://" + formatHostPort(address.host, address.port), topic,
                CalibratedFilter(options.calibrated), std::move(log));
            receiver->start();
            opened.source = receiver->feed();
            opened.summary = receiver->describe() + ", live";
            opened.receiver = std::move(receiver);
            return opened;
        }
        throw SourceError("'" + std::string(text) + "': unknown source scheme '" +
                          std::string(scheme) + "' (known: livelink, facsvatar)");
    }
    if (text == "-") {
        auto receiver = std::make_unique<MediaPipeReceiver>(
            0, "stdin", loadMapping(options), CalibratedFilter(options.calibrated), std::move(log));
        receiver->start();
        opened.source = receiver->feed();
        opened.summary = receiver->describe() + ", live";
        opened.receiver = std::move(receiver);
        return opened;
    }
    if (text.size() > 6 && text.substr(text.size() - 6) == ".jsonl") {
        const std::string origin(text);
        std::ifstream file(origin, std::ios::binary);
        if (!file) throw SourceError(origin + ": cannot open: " + std::strerror(errno));
        CalibratedFilter filter(options.calibrated);
        StreamSource recording =
            parseMediaPipeJsonl(file, origin, loadMapping(options), filter, log);
        std::ostringstream summary;
        summary << origin << ": " << recording.frames.size() << " frames over "
                << recording.durationSeconds() << " s (MediaPipe blendshapes";
        if (recording.neutral_frames > 0)
            summary << ", " << recording.neutral_frames << " without a face";
        summary << "), " << recording.totalBytes() << " bytes";
        opened.summary = summary.str();
        opened.source = std::make_shared<RecordedSource>(std::move(recording));
        return opened;
    }
    StreamSource recording = loadSource(std::filesystem::path(std::string(text)), options.names);
    opened.summary = recording.describe();
    opened.source = std::make_shared<RecordedSource>(std::move(recording));
    return opened;
}

}  // namespace facsimile::stream
