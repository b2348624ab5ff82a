#pragma once
// MediaPipe Face Landmarker blendshapes as JSON lines (docs/ingest.md): one object a line, the
// frame's time and the landmarker's own result form for face_blendshapes, a list per face of its
// 52 categories (`_neutral` and 51 ARKit blendshapes; MediaPipe has no tongueOut):
//
//   {"timestamp_ms": 1234, "face_blendshapes": [[{"index": 0, "score": 0.0,
//     "category_name": "_neutral", "display_name": ""}, ... 52 categories]]}
//
// The JavaScript result's spelling is read too ("timestampMs", "faceBlendshapes": [{"categories":
// [{"categoryName", "score"}...]}]). An empty face list means no face in view. The first face is
// used. Scores go through the ARKit mapping (arkit_mapping.hpp); `_neutral` is ignored, as the
// landmarker's source says to.

#include <array>
#include <cstddef>
#include <istream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "stream/arkit_mapping.hpp"
#include "stream/source.hpp"

namespace facsimile::stream {

inline constexpr std::size_t kMediaPipeBlendshapeCount = 52;
/// Longest line taken: 52 categories in the longest spelling are some 6 kB.
inline constexpr std::size_t kMaxMediaPipeLineBytes = 64 * 1024;

/// The landmarker's 52 category names in its index order ("_neutral" first).
const std::array<std::string_view, kMediaPipeBlendshapeCount>& mediaPipeBlendshapeNames();

/// A line that is not a MediaPipe blendshape result; what() says what is wrong.
class MediaPipeError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

struct MediaPipeFrame {
    double timestamp_ms{0.0};
    bool face{false};                                   ///< false: no face in view
    std::vector<std::pair<std::string, float>> scores;  ///< the first face's, by category name
};

/// Decodes one line. Throws MediaPipeError for what is not JSON, lacks the timestamp or the face
/// list, a category without a name or a finite score, a name MediaPipe does not have, a name
/// twice, or a face without all 52 categories.
MediaPipeFrame decodeMediaPipeLine(std::string_view line);

/// A frame's AU set through the mapping.
facs::Expression mediaPipeExpression(const MediaPipeFrame& frame, const ArkitMapping& mapping);

/// A recording: every line a frame, timed by timestamp_ms from the first frame; a frame without
/// a face holds the last face (no packet). Throws SourceError "ORIGIN:LINE: reason" for a bad
/// line or a timestamp that goes back, and "ORIGIN: no faces" when no line has one.
StreamSource parseMediaPipeJsonl(std::istream& input, const std::string& origin,
                                 const ArkitMapping& mapping, CalibratedFilter& filter,
                                 const IngestLog& log);

}  // namespace facsimile::stream
