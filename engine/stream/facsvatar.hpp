#pragma once
// FACSvatar's messages (docs/ingest.md): ZeroMQ PUB/SUB, three frames a message,
//
//   [topic, timestamp, json]    topic ASCII (subscribers match a prefix); timestamp ASCII
//                               decimal, 100-ns ticks since the Unix epoch; json UTF-8:
//   {"frame": 12, "timestamp": 0.48, "confidence": 0.98, "au_r": {"AU01": 0.2, ...},
//    "gaze": {"gaze_angle_x": -0.1, "gaze_angle_y": 0.05}, "pose": {...}}
//
// with au_r in 0..1 (OpenFace's 0..5 divided by 5). [topic, "", ""] ends a stream. FACSvatar's
// bridge drops frames under confidence 0.7 and turns gaze into AU 61-64; we do the same. Head pose
// is not read (see docs/ingest.md). The codec is pure.

#include <array>
#include <cstdint>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include "facs/notation.hpp"

namespace facsimile::stream {

/// Where FACSvatar's bridge publishes AU-level data (before it becomes blendshapes).
inline constexpr int kFacsvatarAuPort = 5571;
/// Where FACSvatar's bridge takes input modules' messages (they connect a PUB socket to it).
inline constexpr int kFacsvatarBridgePort = 5570;
/// Frames under this confidence are dropped, as FACSvatar's bridge does.
inline constexpr double kFacsvatarMinConfidence = 0.7;
/// Largest message taken, all frames together.
inline constexpr std::size_t kMaxFacsvatarMessageBytes = 64 * 1024;

class FacsvatarError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

struct FacsvatarMessage {
    enum class Kind { Face, LowConfidence, End };
    Kind kind{Kind::Face};
    std::string topic;
    std::uint64_t ticks{0};  ///< 100-ns ticks since the epoch
    double confidence{1.0};
    facs::Expression expression;  ///< Face: au_r and gaze as AUs
};

/// Decodes one multipart message. Throws FacsvatarError for another number of frames, a timestamp
/// that is not decimal digits, JSON that is not an object, an au_r key that is not "AUnn" with a
/// FACS code, a value that is not a finite number, or a message over the size limit.
FacsvatarMessage decodeFacsvatar(std::span<const std::string> frames);

/// The three frames of a message for `expression` at `seconds` into the stream: au_r holds every
/// AU in `keys` (0 when absent, so a FACSvatar front end lets go of an AU that ended), one side's
/// AU at the larger side's value. `keys` should include the expression's AUs.
std::array<std::string, 3> encodeFacsvatar(std::string_view topic, std::uint64_t ticks,
                                           std::int64_t frame_number, double seconds,
                                           const facs::Expression& expression,
                                           const std::set<int>& keys);
/// The end-of-stream message [topic, "", ""].
std::array<std::string, 3> facsvatarEnd(std::string_view topic);

/// "AU01" for 1.
std::string facsvatarKey(int au);

}  // namespace facsimile::stream
