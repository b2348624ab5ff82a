#pragma once
// What `serve` (and the suite's demo server) can stream, picked from the SOURCE text:
//
//   livelink://[HOST:]PORT     Live Link Face over UDP (livelink_receiver.hpp); HOST defaults
//                              to 0.0.0.0, since the phone is on the network, PORT to 11111
//   facsvatar://[HOST:]PORT[/TOPIC]
//                              a FACSvatar stream over ZeroMQ (facsvatar_receiver.hpp); HOST
//                              defaults to 127.0.0.1, PORT to 5571 (its bridge's AU output)
//   FILE.jsonl                 a recording of MediaPipe Face Landmarker blendshapes
//   --follow FILE.csv          an OpenFace CSV still being written (openface_follower.hpp)
//   FILE (a Live Link recording, recognised by its first line: livelink_recording.hpp)
//   -                          the same, live, one line at a time on standard input
//   FILE                       a script or an OpenFace CSV (source.hpp)
//
// Tracker frames go through the ARKit mapping (arkit_mapping.hpp) and lose the AUs the AU library
// in use does not calibrate (logged once each).

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>

#include "stream/arkit_mapping.hpp"
#include "stream/frame_source.hpp"
#include "stream/protocol.hpp"
#include "stream/source.hpp"
#include "stream/tracker_receiver.hpp"

namespace facsimile::facs {
class ExpressionSet;
}

namespace facsimile::stream {

struct IngestOptions {
    /// The ARKit mapping file; empty: the shipped data/mappings/arkit_to_facs.json.
    std::filesystem::path mapping;
    /// The AUs the AU library in use calibrates (nullopt keeps every AU); asked only when a
    /// tracker's frames are read, so a script never needs the library. May be empty.
    std::function<std::optional<std::set<int>>()> calibrated;
    /// Named expressions for scripts (may be null).
    const facs::ExpressionSet* names = nullptr;
    /// How OpenFace CSVs are read (head pose, gaze, baseline).
    OpenFaceOptions openface;
    /// A file: follow an OpenFace CSV still being written (openface_follower.hpp).
    bool follow = false;
    /// livelink:// only: also record every datagram to this file; empty: none.
    std::filesystem::path record;
};

struct OpenedSource {
    std::shared_ptr<FrameSource> source;
    /// The live receiver feeding `source`, already started; null for a recording. Stop it after
    /// the server.
    std::unique_ptr<TrackerReceiver> receiver;
    /// One line for the "serving ..." log.
    std::string summary;
};

/// "", "PORT", "HOST" or "HOST:PORT" with the defaults for what is left out. Throws
/// std::invalid_argument as parseHostPort does.
HostPort parseAddress(std::string_view text, std::string_view default_host, int default_port);

/// Opens and (for a live source) starts what `text` names. Throws SourceError naming the text
/// and the problem (an unknown scheme lists the known ones), or MappingError for the mapping.
OpenedSource openSource(std::string_view text, const IngestOptions& options, IngestLog log);

/// A recorded file of any kind above (a script, an OpenFace CSV, MediaPipe lines, a Live Link
/// recording), for `serve` and `encode`; `summary` (may be null) gets its line for logs. Throws
/// SourceError or MappingError.
StreamSource loadRecording(const std::filesystem::path& path, const IngestOptions& options,
                           const IngestLog& log, std::string* summary = nullptr);

}  // namespace facsimile::stream
