#pragma once
// What the AU stream server sends: a list of packets, loaded once and shared read-only by every
// client. Two kinds of source file:
//
//  - A script: one expression a line, in any text form of facs/notation.hpp ("1+2+5B+26",
//    "{1,6,12,14}", "12:0.75+L14") or by name from data/expressions.json ("happiness"). '#'
//    starts a comment; blank lines are ignored. Untimed: sent as fast as flow control allows.
//  - An OpenFace 2.x CSV (FeatureExtraction output), recognised by its header (a `timestamp`
//    column and AUxx_r columns, found by name). One packet per frame: each AU at AUxx_r / 5,
//    clipped to 0..1 and rounded to 3 decimals; AUs below kOpenFaceIntensityFloor are left out;
//    frames with `success` 0 (no face found) are the neutral packet "{}". Timed by `timestamp`.
//    Head pose and gaze, where the CSV has them, become AU 51-58 and 61-64 less a per-session
//    baseline (openface.hpp).
//
// Every packet is the canonical text of facs::formatPacket: the paper's bytes, no spaces.

#include <cstddef>
#include <filesystem>
#include <istream>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace facsimile::facs {
class ExpressionSet;
}

namespace facsimile::stream {

/// OpenFace intensities below this (after dividing by 5) are left out of the packet: OpenFace's
/// regressors hover around 0.1-0.2 on a resting face, which would otherwise twitch every muscle.
inline constexpr double kOpenFaceIntensityFloor = 0.05;
/// Latest a frame may come after the first, in seconds (about 115 days): a clip is a recording, and
/// the server turns these times into timer deadlines, which must not overflow.
inline constexpr double kMaxSourceSeconds = 1e7;

/// A source file that cannot be served. The message starts with "FILE:LINE:" where a line is to
/// blame, or with "FILE:" otherwise.
class SourceError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

enum class SourceKind { Script, OpenFace };

/// Where the neutral head and gaze of an OpenFace session are taken from: people look at a
/// screen below the camera, and the camera is rarely straight ahead, so raw angles carry an offset
/// of 0.1-0.3 rad in every recording.
enum class BaselineMode {
    Median,  ///< the median over the whole clip's face-found frames (a recorded file)
    Start,   ///< the median over the first `baseline_seconds` (causal: a live feed)
    None,    ///< raw angles: 0 rad is straight at the camera (and no AU 57/58: no zero distance)
};
std::string_view baselineModeName(BaselineMode mode);
/// "median", "start" or "none"; nullopt otherwise.
std::optional<BaselineMode> parseBaselineMode(std::string_view text);

/// How an OpenFace CSV becomes AUs beyond its AUxx_r columns.
struct OpenFaceOptions {
    bool head_pose{true};  ///< pose_R* and pose_Tz -> AU 51-58
    bool gaze{true};       ///< gaze_angle_* less head pose -> AU 61-64
    BaselineMode baseline{BaselineMode::Median};
    double baseline_seconds{2.0};  ///< Start: the opening window
};

struct SourceFrame {
    std::string packet;   ///< exact wire bytes
    double seconds{0.0};  ///< OpenFace: timestamp relative to the first frame; scripts: 0
    int line{0};          ///< 1-based line of the source file it came from
};

struct StreamSource {
    std::string origin;  ///< file name or a label for messages
    SourceKind kind{SourceKind::Script};
    bool timed{false};  ///< true when `seconds` holds a schedule the server should follow
    std::vector<SourceFrame> frames;
    std::size_t neutral_frames{0};  ///< OpenFace: frames sent neutral because success was 0

    std::size_t totalBytes() const;
    /// Seconds from the first frame to the last (0 for untimed sources).
    double durationSeconds() const;
    /// One line for logs: "talk.csv: 490 frames over 19.56 s (OpenFace CSV, 25 fps), 21348 bytes".
    std::string describe() const;
};

/// Parses a script. `names` (may be null) resolves expression names. Throws SourceError
/// "ORIGIN:LINE:COLUMN: reason (in 'text')" for a line that is neither notation nor a name, a
/// packet over kMaxPacketBytes, and "ORIGIN: no expressions" for a script with none.
StreamSource parseScript(std::string_view text, const std::string& origin,
                         const facs::ExpressionSet* names);

/// Parses OpenFace CSV text. Throws SourceError naming the origin and line for a header without
/// `timestamp` or AU intensity columns, a row with the wrong number of fields (a truncated file),
/// a value that is not a number, a timestamp that goes back in time or lies more than
/// kMaxSourceSeconds after the first, or no frames at all.
StreamSource parseOpenFaceCsv(std::istream& input, const std::string& origin,
                              const OpenFaceOptions& options = {});

/// True when a CSV header line (fields separated by ',' with optional spaces) is OpenFace's.
bool isOpenFaceHeader(std::string_view header_line);

/// Loads a source file, telling scripts and OpenFace CSV apart by the first line. A `.csv` file
/// whose header is not OpenFace's is an error rather than a script. Throws SourceError.
StreamSource loadSource(const std::filesystem::path& path, const facs::ExpressionSet* names,
                        const OpenFaceOptions& openface = {});

/// The paper's six basic expressions in Table 4's order (surprise, fear, disgust, anger,
/// happiness, sadness), by name from `names`: the GUI's demo stream. Throws SourceError when a
/// name is missing.
StreamSource basicExpressionsSource(const facs::ExpressionSet& names);

}  // namespace facsimile::stream
