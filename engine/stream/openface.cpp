#include "stream/openface.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <system_error>

#include "facs/au_key.hpp"
#include "stream/csv_fields.hpp"
#include "stream/protocol.hpp"

namespace facsimile::stream {
namespace {

constexpr double kRadiansPerDegree = 3.14159265358979323846 / 180.0;

/// "AU12_r" -> 12; nullopt for any other column name.
std::optional<int> intensityColumnCode(std::string_view name) {
    if (name.size() < 5 || name.size() > 6 || name.substr(0, 2) != "AU" ||
        name.substr(name.size() - 2) != "_r")
        return std::nullopt;
    const std::string_view digits = name.substr(2, name.size() - 4);
    int code = 0;
    auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), code);
    if (ec != std::errc() || ptr != digits.data() + digits.size()) return std::nullopt;
    return code;
}

std::string atLine(const std::string& origin, int line) {
    return origin + ":" + std::to_string(line) + ": ";
}

/// The OpenFace convention for an intensity: clipped to 0..1, 3 decimals, nothing below the floor.
std::optional<float> streamedIntensity(double value) {
    const double rounded = std::round(std::clamp(value, 0.0, 1.0) * 1000.0) / 1000.0;
    if (rounded < kOpenFaceIntensityFloor) return std::nullopt;
    return static_cast<float>(rounded);
}

/// One signed measure as the AU of its sign: `positive_au` for > 0, `negative_au` for < 0.
void appendSigned(double value, double full, int positive_au, int negative_au,
                  facs::Expression& units) {
    if (const std::optional<float> intensity = streamedIntensity(std::abs(value) / full))
        units.units.push_back(
            {value > 0 ? positive_au : negative_au, *intensity, facs::Side::Both});
}

double medianOf(std::vector<double> values) {
    if (values.empty()) return 0.0;
    const std::size_t middle = values.size() / 2;
    std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(middle),
                     values.end());
    double median = values[middle];
    if (values.size() % 2 == 0) {
        median =
            (median + *std::max_element(values.begin(),
                                        values.begin() + static_cast<std::ptrdiff_t>(middle))) /
            2.0;
    }
    return median;
}

}  // namespace

std::string_view baselineModeName(BaselineMode mode) {
    switch (mode) {
        case BaselineMode::Median:
            return "median";
        case BaselineMode::Start:
            return "start";
        case BaselineMode::None:
            return "none";
    }
    return "median";
}

std::optional<BaselineMode> parseBaselineMode(std::string_view text) {
    for (BaselineMode mode : {BaselineMode::Median, BaselineMode::Start, BaselineMode::None})
        if (text == baselineModeName(mode)) return mode;
    return std::nullopt;
}

bool isOpenFaceHeader(std::string_view header_line) {
    bool has_timestamp = false;
    bool has_intensity = false;
    for (std::string_view field : splitCsvFields(withoutByteOrderMark(header_line))) {
        if (field == "timestamp") has_timestamp = true;
        if (intensityColumnCode(field)) has_intensity = true;
    }
    return has_timestamp && has_intensity;
}

OpenFaceRowReader::OpenFaceRowReader(std::string_view header_line, int header_line_number,
                                     std::string origin)
    : origin_(std::move(origin)) {
    for (std::string_view field : splitCsvFields(withoutByteOrderMark(header_line)))
        header_.emplace_back(field);
    std::optional<std::size_t> timestamp;
    std::optional<std::size_t> rx, ry, rz, tz, gx, gy;
    for (std::size_t i = 0; i < header_.size(); ++i) {
        const std::string& name = header_[i];
        if (name == "timestamp") timestamp = i;
        if (name == "success") success_column_ = i;
        if (name == "pose_Rx") rx = i;
        if (name == "pose_Ry") ry = i;
        if (name == "pose_Rz") rz = i;
        if (name == "pose_Tz") tz = i;
        if (name == "gaze_angle_x") gx = i;
        if (name == "gaze_angle_y") gy = i;
        const std::optional<int> code = intensityColumnCode(name);
        if (!code) continue;
        if (!facs::isFacsCode(*code))
            throw SourceError(atLine(origin_, header_line_number) + "column '" + name + "': AU " +
                              std::to_string(*code) + " is not a FACS code");
        for (const AuColumn& earlier : au_columns_)
            if (earlier.au == *code)
                throw SourceError(atLine(origin_, header_line_number) + "column '" + name +
                                  "' repeats AU " + std::to_string(*code));
        au_columns_.push_back({*code, i});
    }
    if (!timestamp)
        throw SourceError(atLine(origin_, header_line_number) +
                          "not an OpenFace CSV: the header has no 'timestamp' column");
    if (au_columns_.empty())
        throw SourceError(
            atLine(origin_, header_line_number) +
            "not an OpenFace CSV: the header has no AU intensity columns (AU01_r...)");
    timestamp_column_ = *timestamp;
    std::sort(au_columns_.begin(), au_columns_.end(),
              [](const AuColumn& a, const AuColumn& b) { return a.au < b.au; });
    if (rx && ry && rz && tz) pose_columns_ = PoseColumns{*rx, *ry, *rz, *tz};
    if (gx && gy) gaze_columns_ = GazeColumns{*gx, *gy};
}

std::optional<OpenFaceRow> OpenFaceRowReader::read(std::string_view line, int line_number) {
    if (trimText(line).empty()) return std::nullopt;
    const std::vector<std::string_view> fields = splitCsvFields(line);
    if (fields.size() != header_.size())
        throw SourceError(atLine(origin_, line_number) + std::to_string(fields.size()) +
                          " fields where the header has " + std::to_string(header_.size()) +
                          (fields.size() < header_.size() ? " (is the file truncated?)" : ""));
    auto number = [&](std::size_t column) {
        const std::optional<double> value = parseFiniteNumber(fields[column]);
        if (!value)
            throw SourceError(atLine(origin_, line_number) + "column '" + header_[column] + "': '" +
                              std::string(fields[column]) + "' is not a number");
        return *value;
    };
    const double timestamp = number(timestamp_column_);
    if (first_timestamp_ && timestamp < previous_timestamp_)
        throw SourceError(atLine(origin_, line_number) + "timestamp " +
                          std::string(fields[timestamp_column_]) +
                          " goes back in time (the previous frame is at " +
                          fixedDecimals(previous_timestamp_, 3) + ")");
    if (!first_timestamp_) first_timestamp_ = timestamp;
    if (timestamp - *first_timestamp_ > kMaxSourceSeconds)
        throw SourceError(atLine(origin_, line_number) + "timestamp " +
                          std::string(fields[timestamp_column_]) + " is more than " +
                          fixedDecimals(kMaxSourceSeconds, 0) + " s after the first frame's");
    previous_timestamp_ = timestamp;

    OpenFaceRow row;
    row.line = line_number;
    row.seconds = timestamp - *first_timestamp_;
    row.face_found = !success_column_ || number(*success_column_) != 0.0;
    if (!row.face_found) return row;
    for (const AuColumn& column : au_columns_) {
        if (const std::optional<float> intensity = streamedIntensity(number(column.index) / 5.0))
            row.units.units.push_back({column.au, *intensity, facs::Side::Both});
    }
    if (pose_columns_) {
        HeadAndGaze measured;
        measured.head_pitch = number(pose_columns_->rx);
        measured.head_yaw = number(pose_columns_->ry);
        measured.head_roll = number(pose_columns_->rz);
        measured.head_distance_mm = number(pose_columns_->tz);
        if (gaze_columns_) {
            // Camera-space gaze holds the head's rotation; take it out for eye-in-head.
            measured.eye_yaw = number(gaze_columns_->x) + measured.head_yaw;
            measured.eye_pitch = number(gaze_columns_->y) - measured.head_pitch;
        }
        row.head_and_gaze = measured;
    } else if (gaze_columns_) {
        HeadAndGaze measured;
        measured.eye_yaw = number(gaze_columns_->x);
        measured.eye_pitch = number(gaze_columns_->y);
        row.head_and_gaze = measured;
    }
    return row;
}

HeadAndGaze medianHeadAndGaze(std::span<const HeadAndGaze> samples) {
    auto median = [&](double HeadAndGaze::*field) {
        std::vector<double> values;
        values.reserve(samples.size());
        for (const HeadAndGaze& sample : samples) values.push_back(sample.*field);
        return medianOf(std::move(values));
    };
    HeadAndGaze result;
    for (double HeadAndGaze::*field :
         {&HeadAndGaze::head_pitch, &HeadAndGaze::head_yaw, &HeadAndGaze::head_roll,
          &HeadAndGaze::head_distance_mm, &HeadAndGaze::eye_yaw, &HeadAndGaze::eye_pitch})
        result.*field = median(field);
    return result;
}

HeadAndGaze RunningBaseline::update(const OpenFaceRow& row) {
    if (frozen_ || !row.head_and_gaze) return baseline_;
    if (!samples_.empty() && row.seconds > seconds_) {
        frozen_ = true;
        samples_.clear();
        samples_.shrink_to_fit();
        return baseline_;
    }
    samples_.push_back(*row.head_and_gaze);
    baseline_ = medianHeadAndGaze(samples_);
    return baseline_;
}

void appendHeadAndEyeUnits(const HeadAndGaze& measured, const HeadAndGaze& baseline,
                           const OpenFaceOptions& options, facs::Expression& units) {
    const double head_full = kHeadRotationFullDegrees * kRadiansPerDegree;
    const double eye_full = kEyeRotationFullDegrees * kRadiansPerDegree;
    if (options.head_pose) {
        appendSigned(measured.head_yaw - baseline.head_yaw, head_full, 52, 51, units);
        appendSigned(measured.head_pitch - baseline.head_pitch, head_full, 54, 53, units);
        appendSigned(measured.head_roll - baseline.head_roll, head_full, 55, 56, units);
        // Distance has no natural zero: without a baseline there is no forward or back.
        if (options.baseline != BaselineMode::None)
            appendSigned(baseline.head_distance_mm - measured.head_distance_mm, kHeadShiftFullMm,
                         57, 58, units);
    }
    if (options.gaze) {
        appendSigned(measured.eye_yaw - baseline.eye_yaw, eye_full, 61, 62, units);
        appendSigned(measured.eye_pitch - baseline.eye_pitch, eye_full, 64, 63, units);
    }
    std::sort(units.units.begin(), units.units.end(),
              [](const facs::AuActivation& a, const facs::AuActivation& b) { return a.au < b.au; });
}

SourceFrame openFaceFrame(const OpenFaceRow& row, const HeadAndGaze& baseline,
                          const OpenFaceOptions& options, const std::string& origin) {
    facs::Expression expression = row.units;
    if (row.face_found && row.head_and_gaze)
        appendHeadAndEyeUnits(*row.head_and_gaze, baseline, options, expression);
    SourceFrame frame;
    frame.packet = facs::formatPacket(expression);
    frame.seconds = row.seconds;
    frame.line = row.line;
    if (frame.packet.size() > kMaxPacketBytes)
        throw SourceError(atLine(origin, row.line) + "the packet would be " +
                          std::to_string(frame.packet.size()) + " bytes, over the protocol's " +
                          std::to_string(kMaxPacketBytes) + "-byte limit");
    return frame;
}

StreamSource parseOpenFaceCsv(std::istream& input, const std::string& origin,
                              const OpenFaceOptions& options) {
    StreamSource source;
    source.origin = origin;
    source.kind = SourceKind::OpenFace;
    source.timed = true;

    std::string line;
    int line_number = 0;
    // The header: the first line that is not blank.
    while (std::getline(input, line)) {
        ++line_number;
        if (!trimText(line).empty()) break;
    }
    if (trimText(line).empty()) throw SourceError(origin + ": empty file, no OpenFace header");
    OpenFaceRowReader reader(line, line_number, origin);

    std::vector<OpenFaceRow> rows;
    while (std::getline(input, line)) {
        ++line_number;
        std::optional<OpenFaceRow> row = reader.read(line, line_number);
        if (!row) continue;
        if (!row->face_found) ++source.neutral_frames;
        rows.push_back(std::move(*row));
    }
    if (input.bad()) throw SourceError(origin + ": read error: " + std::strerror(errno));
    if (rows.empty()) throw SourceError(origin + ": the OpenFace CSV has no frames");

    // The whole clip is at hand, so the median baseline can look at all of it.
    HeadAndGaze baseline{};
    if (options.baseline == BaselineMode::Median) {
        std::vector<HeadAndGaze> samples;
        for (const OpenFaceRow& row : rows)
            if (row.head_and_gaze) samples.push_back(*row.head_and_gaze);
        baseline = medianHeadAndGaze(samples);
    }
    RunningBaseline running(options.baseline_seconds);
    for (const OpenFaceRow& row : rows) {
        if (options.baseline == BaselineMode::Start) baseline = running.update(row);
        source.frames.push_back(openFaceFrame(row, baseline, options, origin));
    }
    return source;
}

}  // namespace facsimile::stream
