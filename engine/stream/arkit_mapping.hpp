#pragma once
// From the trackers' ARKit curves to FACS action units, as data: data/mappings/arkit_to_facs.json
// (docs/ingest.md). Live Link Face (61 curves: 52 blendshapes, head and eye rotations) and
// MediaPipe's Face Landmarker (51 of the blendshapes) both name their curves the ARKit way, so one
// table serves both.
//
//  - A blendshape row: curve -> AU on a side (the subject's own left/right, or both); the curve's
//    value 0..1 is the AU's intensity.
//  - A rotation row: a signed angle (degrees/180, Live Link's form) -> positive_au for a positive
//    angle, negative_au for a negative one, at full intensity from full_degrees on.
//  - A row with "au": null is a curve FACS has no action for: it is dropped.
//
// Several curves on one AU and side (both eyes' gaze, the two lip rolls): the largest wins. An AU
// acting on both sides at one intensity is written once, bilateral ("12:0.5", not
// "L12:0.5,R12:0.5").
//
// Everything here is pure and single-threaded; a loaded ArkitMapping is immutable and may be
// shared.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "facs/notation.hpp"

namespace facsimile::stream {

/// Intensities below this are left out of a tracker's packet: trackers hover a few hundredths
/// above zero on a resting face, which would otherwise send every AU in every frame.
inline constexpr float kTrackerIntensityFloor = 0.05f;
/// Intensities are rounded to whole hundredths (this many steps per unit): finer than any
/// tracker's noise, and short packets.
inline constexpr float kTrackerIntensitySteps = 100.0f;

/// A mapping file that cannot be used; the message names the file, the row and the field.
class MappingError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

struct ArkitRow {
    std::string arkit;  ///< the curve's ARKit name, "eyeBlinkLeft"
    enum class Kind { Blendshape, Rotation, Unmapped } kind{Kind::Unmapped};
    int au{0};  ///< Blendshape
    facs::Side side{facs::Side::Both};
    int positive_au{0};  ///< Rotation
    int negative_au{0};
    double full_degrees{0.0};
    std::string source;  ///< where the row comes from
    std::string note;
};

class ArkitMapping {
  public:
    static constexpr std::string_view kFormat = "facsimile.arkit-to-facs";
    /// Throws MappingError for a missing field, an AU that is not a FACS code, an unknown side,
    /// full_degrees outside (0, 180], a curve named twice.
    static ArkitMapping parse(std::string_view json_text, const std::string& origin);
    static ArkitMapping load(const std::filesystem::path& path);
    /// data/mappings/arkit_to_facs.json in the data directory.
    static ArkitMapping loadShipped();

    const std::vector<ArkitRow>& rows() const { return rows_; }
    const ArkitRow* find(std::string_view arkit) const;

  private:
    std::vector<ArkitRow> rows_;
    std::unordered_map<std::string, std::size_t> by_name_;
};

/// Collects AU intensities for one frame and writes them as an expression (see the header).
class AuAccumulator {
  public:
    /// Keeps the largest intensity given for `au` on `side`; clamps to 0..1, ignores NaN.
    void add(int au, facs::Side side, float intensity);
    /// Rounded to whole hundredths, below kTrackerIntensityFloor left out, ordered by AU.
    facs::Expression expression() const;

  private:
    std::map<std::pair<int, facs::Side>, float> largest_;
};

/// Adds one curve's value through its row; an unknown curve or an unmapped one adds nothing.
/// Rotation values are degrees/180.
void addCurve(const ArkitMapping& mapping, std::string_view arkit, float value,
              AuAccumulator& into);

/// Drops the AUs the AU library in use does not calibrate (an AU the rig has no muscles for yet),
/// and says which ones the first time each is dropped.
class CalibratedFilter {
  public:
    /// nullopt: keep everything.
    explicit CalibratedFilter(std::optional<std::set<int>> calibrated = std::nullopt)
        : calibrated_(std::move(calibrated)) {}
    /// Removes uncalibrated AUs from `expression`; returns those not reported before.
    std::vector<int> apply(facs::Expression& expression);
    std::uint64_t droppedActivations() const { return dropped_; }

  private:
    std::optional<std::set<int>> calibrated_;
    std::set<int> reported_;
    std::uint64_t dropped_ = 0;
};

/// "ORIGIN: AU 51, 52 and 61 are not calibrated ...: dropped" for a log line.
std::string describeDropped(const std::vector<int>& aus, std::string_view origin);

/// Where a tracker's log lines go (the server's log in `serve`); called from the tracker's
/// receiving thread, one line at a time.
using IngestLog = std::function<void(const std::string& line)>;

/// A tracker frame's packet: `expression` without the uncalibrated AUs (logged the first time
/// through `log`, if set), in the paper's text.
std::string ingestPacket(facs::Expression expression, CalibratedFilter& filter,
                         const IngestLog& log, std::string_view origin);

}  // namespace facsimile::stream
