#pragma once
// What `serve` (and the suite's demo server) can stream, picked from the SOURCE text:
//
//   livelink://[HOST:]PORT     Live Link Face over UDP (livelink_receiver.hpp); HOST defaults
//                              to 0.0.0.0, since the phone is on the network, PORT to 11111
//   facsvatar://[HOST:]PORT[/TOPIC]
//                              a FACSvatar stream over ZeroMQ (facsvatar_receiver.hpp); HOST
//                              defaults to 127.0.0.1, PORT to 5571 (its bridge's AU output)
//   FILE.jsonl                 a recording of MediaPipe Face Landmarker blendshapes
//   -                          the same, live, one line at a time on standard input
//   FILE                       a script or an OpenFace CSV (source.hpp)
//
// Tracker frames go through the ARKit mapping (arkit_mapping.hpp) and lose the AUs the AU library
// in use does not calibrate (logged once each).

#include <filesystem>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <string_view>

#include "stream/arkit_mapping.hpp"
#include "stream/frame_source.hpp"
#include "stream/protocol.hpp"
#include "stream/tracker_receiver.hpp"

namespace facsimile::facs {
class ExpressionSet;
}

namespace facsimile::stream {

struct IngestOptions {
    /// The ARKit mapping file; empty: the shipped data/mappings/arkit_to_facs.json.
    std::filesystem::path mapping;
    /// The AUs the AU library in use calibrates; nullopt keeps every AU.
    std::optional<std::set<int>> calibrated;
    /// Named expressions for scripts (may be null).
    const facs::ExpressionSet* names = nullptr;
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

/// True when `text` names a live source or tracker format rather than a script or CSV.
bool isIngestSource(std::string_view text);

/// Opens and (for a live source) starts what `text` names. Throws SourceError naming the text
/// and the problem (an unknown scheme lists the known ones), or MappingError for the mapping.
OpenedSource openSource(std::string_view text, const IngestOptions& options, IngestLog log);

}  // namespace facsimile::stream
