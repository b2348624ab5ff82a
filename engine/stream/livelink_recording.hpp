#pragma once
// A Live Link recording (livelink.hpp, kLiveLinkRecordingMagic) served or measured like any
// recorded source: every face datagram a frame at its recorded time, through the ARKit mapping.

#include <istream>
#include <string>

#include "stream/arkit_mapping.hpp"
#include "stream/source.hpp"

namespace facsimile::stream {

/// Frames of the faces in the recording, timed from the first face; "no face" datagrams hold
/// the last face (counted in neutral_frames); malformed datagrams are skipped and logged (the
/// first few, then counted). Throws SourceError "ORIGIN: reason" for a file that is not a
/// recording, a record cut short, a time that is not finite or goes back, or no face at all.
StreamSource parseLiveLinkRecording(std::istream& input, const std::string& origin,
                                    const ArkitMapping& mapping, CalibratedFilter& filter,
                                    const IngestLog& log);

/// True when `first_bytes` start like a Live Link recording.
bool isLiveLinkRecording(std::string_view first_bytes);

}  // namespace facsimile::stream
