// OpenFace head pose and gaze become AU 51-58 and 61-64 with OpenFace's own signs, less a
// per-session baseline; they travel as ordinary AUs in every mode.

#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>

#include "face/face_model.hpp"
#include "facs/notation.hpp"
#include "skip.hpp"
#include "stream/encoding.hpp"
#include "stream/openface.hpp"
#include "stream/source.hpp"

using namespace facsimile;
using stream::BaselineMode;
using stream::OpenFaceOptions;

namespace {

constexpr double kPoseDegree = 3.14159265358979323846 / 180.0;

// One row of a synthetic CSV with the columns in OpenFace's order; angles in degrees.
struct PoseRow {
    double gaze_x{0}, gaze_y{0}, tz{300}, rx{0}, ry{0}, rz{0}, au12{0}, au45{0};
    int success{1};
};

std::string poseGazeCsv(const std::vector<PoseRow>& rows) {
    std::ostringstream out;
    out << "frame, face_id, timestamp, confidence, success, gaze_angle_x, gaze_angle_y, pose_Tx, "
           "pose_Ty, pose_Tz, pose_Rx, pose_Ry, pose_Rz, AU12_r, AU45_r\n";
    for (std::size_t i = 0; i < rows.size(); ++i) {
        const PoseRow& r = rows[i];
        out << i + 1 << ", 0, " << 0.04 * static_cast<double>(i) << ", 0.98, " << r.success << ", "
            << r.gaze_x * kPoseDegree << ", " << r.gaze_y * kPoseDegree << ", 1.0, 2.0, " << r.tz
            << ", " << r.rx * kPoseDegree << ", " << r.ry * kPoseDegree << ", "
            << r.rz * kPoseDegree << ", " << r.au12 << ", " << r.au45 << "\n";
    }
    return out.str();
}

std::vector<std::string> poseGazePackets(const std::vector<PoseRow>& rows,
                                         OpenFaceOptions options) {
    std::istringstream input(poseGazeCsv(rows));
    const stream::StreamSource source = stream::parseOpenFaceCsv(input, "synthetic.csv", options);
    std::vector<std::string> packets;
    for (const auto& frame : source.frames) packets.push_back(frame.packet);
    return packets;
}

OpenFaceOptions rawAngles() {
    OpenFaceOptions options;
    options.baseline = BaselineMode::None;
    return options;
}

std::filesystem::path openFaceClip() {
    return std::filesystem::path(FACSIMILE_TEST_SHARED_DIR) / "fixtures" / "openface" /
           "facsvatar-demo-raw.csv";
}

}  // namespace

TEST_CASE("every head sign: OpenFace's pose_R* to AU 51-56 at 40 degrees for intensity 1") {
    // pose_Ry > 0: the nose to image left, the head turned to the subject's right (52).
    // pose_Rx > 0: head down (54). pose_Rz > 0: crown to image right, towards the left
    // shoulder (55).
    PoseRow right_turn, left_turn, down, up, tilt_left, tilt_right;
    right_turn.ry = 20;
    left_turn.ry = -20;
    down.rx = 10;
    up.rx = -30;
    tilt_left.rz = 40;
    tilt_right.rz = -60;  // beyond the range: clipped at 1
    // Gaze that moves with the head, so the eyes stay put in it.
    right_turn.gaze_x = -20;
    left_turn.gaze_x = 20;
    down.gaze_y = 10;
    up.gaze_y = -30;
    const auto packets =
        poseGazePackets({right_turn, left_turn, down, up, tilt_left, tilt_right}, rawAngles());
    CHECK(packets[0] == "{52:0.5}");
    CHECK(packets[1] == "{51:0.5}");
    CHECK(packets[2] == "{54:0.25}");
    CHECK(packets[3] == "{53:0.75}");
    CHECK(packets[4] == "{55}");
    CHECK(packets[5] == "{56}");
}

TEST_CASE("every eye sign: gaze less head pose to AU 61-64 at 30 degrees for intensity 1") {
    // gaze_angle_x > 0 looks to image right, the subject's left (61); gaze_angle_y > 0 is down.
    PoseRow left, right, down, up, turned_head_eyes_ahead_of_it;
    left.gaze_x = 15;
    right.gaze_x = -6;
    down.gaze_y = 30;
    up.gaze_y = -15;
    // The head turned 20 degrees right (pose_Ry +20) and the eyes 10 degrees further right in the
    // camera (gaze -30): eye-in-head is 10 degrees right.
    turned_head_eyes_ahead_of_it.ry = 20;
    turned_head_eyes_ahead_of_it.gaze_x = -30;
    const auto packets =
        poseGazePackets({left, right, down, up, turned_head_eyes_ahead_of_it}, rawAngles());
    CHECK(packets[0] == "{61:0.5}");
    CHECK(packets[1] == "{62A}");  // 0.2 is exactly A
    CHECK(packets[2] == "{64}");
    CHECK(packets[3] == "{63:0.5}");
    CHECK(packets[4] == "{52:0.5,62:0.333}");
}

TEST_CASE("a session's baseline: the median, or the opening seconds; distance needs one") {
    // Someone who looks at a screen below the camera, the camera a little to one side.
    std::vector<PoseRow> rows(9);
    for (PoseRow& r : rows) {
        r.gaze_y = 14;
        r.ry = 6;
        r.gaze_x = -6;
        r.tz = 300;
    }
    rows[8].ry = 6 + 20;       // one real turn to the right...
    rows[8].gaze_x = -6 - 20;  // ... the eyes with it
    rows[7].tz = 300 - 15;     // and a lean forward of 15 mm
    {
        const auto packets = poseGazePackets(rows, OpenFaceOptions{});
        for (std::size_t i = 0; i < 7; ++i) CHECK(packets[i] == "{}");
        CHECK(packets[7] == "{57:0.5}");
        CHECK(packets[8] == "{52:0.5}");
    }
    {
        // Raw: the offsets show as a constant look down and a turn; no distance without a base.
        const auto packets = poseGazePackets(rows, rawAngles());
        CHECK(packets[0] == "{52:0.15,64:0.467}");
        CHECK(packets[7] == packets[0]);
    }
    {
        // Start: causal, the median of what came in the opening window.
        OpenFaceOptions start;
        start.baseline = BaselineMode::Start;
        start.baseline_seconds = 0.1;  // the first three rows
        const auto packets = poseGazePackets(rows, start);
        CHECK(packets[0] == "{}");
        CHECK(packets[8] == "{52:0.5}");
    }
}

TEST_CASE("--no-pose and --no-gaze leave their AUs out; AU 45 blinks come through") {
    PoseRow r;
    r.ry = 20;
    r.gaze_x = 10;
    r.au45 = 4.0;
    r.au12 = 2.5;
    OpenFaceOptions no_pose = rawAngles();
    no_pose.head_pose = false;
    OpenFaceOptions no_gaze = rawAngles();
    no_gaze.gaze = false;
    CHECK(poseGazePackets({r}, rawAngles())[0] == "{12:0.5,45:0.8,52:0.5,61:1}");
    CHECK(poseGazePackets({r}, no_pose)[0] == "{12:0.5,45:0.8,61:1}");
    CHECK(poseGazePackets({r}, no_gaze)[0] == "{12:0.5,45:0.8,52:0.5}");
    // No face: neutral, head and eyes included.
    r.success = 0;
    CHECK(poseGazePackets({r}, rawAngles())[0] == "{}");
}

TEST_CASE("the rig's head and eye ranges are the ones the OpenFace mapping divides by") {
    const face::FaceModel model =
        face::FaceModel::load(std::string(FACSIMILE_TEST_DATA_DIR) + "/face/rig.json");
    struct Expect {
        const char* channel;
        double amount;
    };
    const double scale = model.rig.placementScale();
    for (const Expect& e : {Expect{"Head_Turn_Left", stream::kHeadRotationFullDegrees},
                            Expect{"Head_Turn_Right", -stream::kHeadRotationFullDegrees},
                            Expect{"Head_Up", stream::kHeadRotationFullDegrees},
                            Expect{"Head_Down", -stream::kHeadRotationFullDegrees},
                            Expect{"Head_Tilt_Left", stream::kHeadRotationFullDegrees},
                            Expect{"Head_Tilt_Right", -stream::kHeadRotationFullDegrees},
                            Expect{"Head_Forward", stream::kHeadShiftFullMm / 10.0 * scale},
                            Expect{"Head_Back", -stream::kHeadShiftFullMm / 10.0 * scale},
                            Expect{"Eyes_Left", stream::kEyeRotationFullDegrees},
                            Expect{"Eyes_Right", -stream::kEyeRotationFullDegrees},
                            Expect{"Eyes_Up", stream::kEyeRotationFullDegrees},
                            Expect{"Eyes_Down", -stream::kEyeRotationFullDegrees}}) {
        CAPTURE(e.channel);
        const auto index = model.rig.channelIndex(e.channel);
        REQUIRE(index);
        CHECK(model.rig.channel(*index).motion.amount == doctest::Approx(e.amount));
    }
}

TEST_CASE("head and eye AUs travel in the paper's packets, changes and keyframes alike") {
    std::vector<PoseRow> rows;
    for (int i = 0; i < 50; ++i) {
        PoseRow r;
        r.ry = 25.0 * std::sin(i / 8.0);
        r.rx = 10.0 * std::sin(i / 5.0);
        r.gaze_x = -r.ry + 12.0 * std::cos(i / 6.0);
        r.gaze_y = r.rx;
        r.au12 = 2.0 + 2.0 * std::sin(i / 7.0);
        rows.push_back(r);
    }
    std::istringstream input(poseGazeCsv(rows));
    const stream::StreamSource source = stream::parseOpenFaceCsv(input, "synthetic.csv");
    const stream::AuTrack track = stream::trackOf(source, stream::frameTimes(source, std::nullopt));
    stream::EncoderSettings settings;
    const stream::EncodingReport full = stream::encodeStream(source, track, settings);
    CHECK(full.server_bytes.find("51:") != std::string::npos);
    CHECK(full.server_bytes.find("52:") != std::string::npos);
    CHECK(full.server_bytes.find("61:") != std::string::npos);
    CHECK(full.fidelity.max_abs_error < 1e-6);
    settings.mode = stream::StreamMode::Changes;
    const stream::EncodingReport changes = stream::encodeStream(source, track, settings);
    CHECK(changes.fidelity.max_abs_error <= 0.01 + 1e-5);
    settings.mode = stream::StreamMode::Keyframes;
    settings.tolerance = 0.05;
    const stream::EncodingReport keyframes = stream::encodeStream(source, track, settings);
    CHECK(keyframes.fidelity.max_abs_error <= 0.05 + 1e-5);
    CHECK(keyframes.bytes() < full.bytes());
}

TEST_CASE("the real clip turns, nods and tilts: pose and gaze add AUs within their ranges") {
    if (!std::filesystem::exists(openFaceClip())) {
        facsimile::test::skip(openFaceClip().string() + " is absent");
        return;
    }
    const stream::StreamSource with = stream::loadSource(openFaceClip(), nullptr);
    OpenFaceOptions neither;
    neither.head_pose = false;
    neither.gaze = false;
    const stream::StreamSource without = stream::loadSource(openFaceClip(), nullptr, neither);
    REQUIRE(with.frames.size() == without.frames.size());
    std::size_t head_frames = 0, eye_frames = 0;
    for (const auto& frame : with.frames) {
        const facs::Expression e = facs::parseExpression(frame.packet);
        bool head = false, eyes = false;
        for (const auto& unit : e.units) {
            head = head || (unit.au >= 51 && unit.au <= 58);
            eyes = eyes || (unit.au >= 61 && unit.au <= 64);
        }
        head_frames += head;
        eye_frames += eyes;
    }
    CHECK(head_frames > with.frames.size() / 4);  // the clip's tilt swings by 0.4 rad
    CHECK(eye_frames > 0);
    CHECK(with.totalBytes() > without.totalBytes());
}
