#pragma once
// OpenFace 2.x CSV rows, one at a time: the header's columns found by name, then each data row
// turned into AUs (AUxx_r / 5), head pose and gaze. A recorded file (parseOpenFaceCsv in
// source.hpp) and a file still being written (a live follower) share this reader, so both make
// the same packets from the same rows.
//
// Head and eyes, with OpenFace's own signs (shared/research/whole-head-gaze-and-fer.md §B2):
// pose_Rx > 0 pitches the head down (AU 54; < 0 is 53), pose_Ry > 0 turns it to the subject's
// right (52; < 0 is 51), pose_Rz > 0 tilts it to the left shoulder (55; < 0 is 56); a smaller
// pose_Tz (mm from the camera) is the head forward (57; larger is 58). Gaze is in camera space,
// so eye-in-head is gaze_angle_x + pose_Ry (> 0: the subject's left, 61; < 0: 62) and
// gaze_angle_y - pose_Rx (> 0: down, 64; < 0: up, 63). Each angle, less the session's baseline,
// becomes an intensity by the rig's range for it (the constants below, which
// data/face/rig.json's head and eye channels match; a test checks), so the face turns by the
// angle OpenFace measured.
//
// One thread; the reader keeps the previous timestamp to reject rows that go back in time.

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "facs/notation.hpp"
#include "stream/source.hpp"

namespace facsimile::stream {

/// The angle (or distance) at intensity 1 of each head and eye AU: the rig's ranges.
inline constexpr double kHeadRotationFullDegrees = 40.0;  ///< AU 51-56
inline constexpr double kHeadShiftFullMm = 30.0;          ///< AU 57, 58
inline constexpr double kEyeRotationFullDegrees = 30.0;   ///< AU 61-64

/// Head pose and eye-in-head gaze of one row, in OpenFace's signs (radians, mm).
struct HeadAndGaze {
    double head_pitch{0}, head_yaw{0}, head_roll{0};  ///< pose_Rx, pose_Ry, pose_Rz
    double head_distance_mm{0};                       ///< pose_Tz
    double eye_yaw{0}, eye_pitch{0};                  ///< gaze less head rotation
};

/// One data row, read.
struct OpenFaceRow {
    int line{0};
    double seconds{0};  ///< since the first row's timestamp
    bool face_found{true};
    facs::Expression units;  ///< from AUxx_r, floor and rounding applied; empty with no face
    std::optional<HeadAndGaze> head_and_gaze;  ///< when the CSV has the columns and a face
};

class OpenFaceRowReader {
  public:
    /// Finds the columns of `header_line` (line `header_line_number` of `origin`). Throws
    /// SourceError "ORIGIN:LINE: ..." for a header without `timestamp` or AU intensity columns,
    /// an AU column that is not a FACS code, or one given twice.
    OpenFaceRowReader(std::string_view header_line, int header_line_number, std::string origin);

    /// Reads one data row; nullopt for a blank line. Throws SourceError naming the line for the
    /// wrong number of fields, a value that is not a number, or a timestamp that goes back in
    /// time or lies more than kMaxSourceSeconds after the first.
    std::optional<OpenFaceRow> read(std::string_view line, int line_number);

    std::size_t columnCount() const { return header_.size(); }
    bool hasHeadPose() const { return pose_columns_.has_value(); }
    bool hasGaze() const { return gaze_columns_.has_value(); }
    const std::string& origin() const { return origin_; }

  private:
    struct AuColumn {
        int au;
        std::size_t index;
    };
    struct PoseColumns {
        std::size_t rx, ry, rz, tz;
    };
    struct GazeColumns {
        std::size_t x, y;
    };
    std::string origin_;
    std::vector<std::string> header_;
    std::size_t timestamp_column_{0};
    std::optional<std::size_t> success_column_;
    std::vector<AuColumn> au_columns_;
    std::optional<PoseColumns> pose_columns_;
    std::optional<GazeColumns> gaze_columns_;
    std::optional<double> first_timestamp_;
    double previous_timestamp_{0.0};
};

/// The per-axis median of `samples` (all zero when empty).
HeadAndGaze medianHeadAndGaze(std::span<const HeadAndGaze> samples);

/// A causal baseline for a live feed (BaselineMode::Start): the median of the face-found rows
/// seen so far, frozen once `seconds` have passed since the first.
class RunningBaseline {
  public:
    explicit RunningBaseline(double seconds) : seconds_(seconds) {}
    /// Takes a row in order and returns the baseline to use for it.
    HeadAndGaze update(const OpenFaceRow& row);
    bool frozen() const { return frozen_; }

  private:
    double seconds_;
    bool frozen_{false};
    std::vector<HeadAndGaze> samples_;
    HeadAndGaze baseline_{};
};

/// The AUs of a row less `baseline` (AU 51-58 with options.head_pose, 61-64 with options.gaze;
/// no 57 or 58 with BaselineMode::None, since distance has no natural zero),
/// appended to `units`; each at |angle| / its range, clipped to 0..1, rounded to 3 decimals and
/// left out below kOpenFaceIntensityFloor, as OpenFace's own AUs are.
void appendHeadAndEyeUnits(const HeadAndGaze& measured, const HeadAndGaze& baseline,
                           const OpenFaceOptions& options, facs::Expression& units);

/// The wire packet of a row: its AUs and, with a face, its head and eye AUs. Throws SourceError
/// naming the line when the packet would exceed the protocol's limit.
SourceFrame openFaceFrame(const OpenFaceRow& row, const HeadAndGaze& baseline,
                          const OpenFaceOptions& options, const std::string& origin);

}  // namespace facsimile::stream
