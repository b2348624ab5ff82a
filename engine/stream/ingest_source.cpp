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
#include "stream/livelink_recording.hpp"
#include "stream/mediapipe.hpp"
#include "stream/mediapipe_receiver.hpp"
#include "stream/openface_follower.hpp"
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

/// A live source: its receiver started, its feed what the server reads.
OpenedSource started(std::unique_ptr<TrackerReceiver> receiver) {
    receiver->start();
    OpenedSource opened;
    opened.source = receiver->feed();
    opened.summary = receiver->describe() + ", live";
    opened.receiver = std::move(receiver);
    return opened;
}

CalibratedFilter trackerFilter(const IngestOptions& options) {
    return CalibratedFilter(options.calibrated ? options.calibrated() : std::nullopt);
}

}  // namespace

OpenedSource openSource(std::string_view text, const IngestOptions& options, IngestLog log) {
    if (!options.record.empty() && !text.starts_with("livelink://"))
        throw SourceError("--record " + options.record.string() +
                          ": only a livelink:// source can be recorded");
    if (options.follow) {
        if (text == "-" || text.find(kSchemeSeparator) != std::string_view::npos)
            throw SourceError("--follow " + std::string(text) +
                              ": --follow takes an OpenFace CSV file that is being written");
        return started(std::make_unique<OpenFaceFollower>(std::filesystem::path(std::string(text)),
                                                          options.openface, std::move(log)));
    }
    OpenedSource opened;
    if (const std::size_t separator = text.find(kSchemeSeparator);
        separator != std::string_view::npos) {
        const std::string_view scheme = text.substr(0, separator);
        const std::string_view rest = text.substr(separator + kSchemeSeparator.size());
        if (scheme == "livelink") {
            auto receiver = std::make_unique<LiveLinkReceiver>(
                parseListenAddress(text, rest, "0.0.0.0", kLiveLinkDefaultPort),
                loadMapping(options), trackerFilter(options), std::move(log));
            if (!options.record.empty()) receiver->recordTo(options.record);
            return started(std::move(receiver));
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
                trackerFilter(options), std::move(log));
            return started(std::move(receiver));
        }
        throw SourceError("'" + std::string(text) + "': unknown source scheme '" +
                          std::string(scheme) + "' (known: livelink, facsvatar)");
    }
    if (text == "-") {
        auto receiver = std::make_unique<MediaPipeReceiver>(0, "stdin", loadMapping(options),
                                                            trackerFilter(options), std::move(log));
        return started(std::move(receiver));
    }
    StreamSource recording =
        loadRecording(std::filesystem::path(std::string(text)), options, log, &opened.summary);
    opened.source = std::make_shared<RecordedSource>(std::move(recording));
    return opened;
}

StreamSource loadRecording(const std::filesystem::path& path, const IngestOptions& options,
                           const IngestLog& log, std::string* summary) {
    const std::string origin = path.string();
    std::ifstream file(path, std::ios::binary);
    if (!file) throw SourceError(origin + ": cannot open: " + std::strerror(errno));
    std::string start(kLiveLinkRecordingMagic.size(), '\0');
    file.read(start.data(), static_cast<std::streamsize>(start.size()));
    start.resize(static_cast<std::size_t>(file.gcount()));
    file.clear();
    file.seekg(0);
    const bool jsonl = path.extension() == ".jsonl";
    if (!jsonl && !isLiveLinkRecording(start)) {
        StreamSource recording = loadSource(path, options.names, options.openface);
        if (summary) *summary = recording.describe();
        return recording;
    }
    CalibratedFilter filter = trackerFilter(options);
    StreamSource recording =
        jsonl ? parseMediaPipeJsonl(file, origin, loadMapping(options), filter, log)
              : parseLiveLinkRecording(file, origin, loadMapping(options), filter, log);
    if (summary) {
        std::ostringstream text;
        text << origin << ": " << recording.frames.size() << " frames over "
             << recording.durationSeconds() << " s ("
             << (jsonl ? "MediaPipe blendshapes" : "Live Link recording");
        if (recording.neutral_frames > 0)
            text << ", " << recording.neutral_frames << " without a face";
        text << "), " << recording.totalBytes() << " bytes";
        *summary = text.str();
    }
    return recording;
}

}  // namespace facsimile::stream
