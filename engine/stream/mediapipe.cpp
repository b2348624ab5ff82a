#include "stream/mediapipe.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

namespace facsimile::stream {
namespace {

using MediaPipeJson = nlohmann::json;

const MediaPipeJson* member(const MediaPipeJson& object, const char* snake, const char* camel) {
    if (auto found = object.find(snake); found != object.end()) return &*found;
    if (auto found = object.find(camel); found != object.end()) return &*found;
    return nullptr;
}

bool isBlendshapeName(std::string_view name) {
    for (std::string_view known : mediaPipeBlendshapeNames())
        if (known == name) return true;
    return false;
}

}  // namespace

const std::array<std::string_view, kMediaPipeBlendshapeCount>& mediaPipeBlendshapeNames() {
    static const std::array<std::string_view, kMediaPipeBlendshapeCount> names{
        "_neutral",         "browDownLeft",      "browDownRight",      "browInnerUp",
        "browOuterUpLeft",  "browOuterUpRight",  "cheekPuff",          "cheekSquintLeft",
        "cheekSquintRight", "eyeBlinkLeft",      "eyeBlinkRight",      "eyeLookDownLeft",
        "eyeLookDownRight", "eyeLookInLeft",     "eyeLookInRight",     "eyeLookOutLeft",
        "eyeLookOutRight",  "eyeLookUpLeft",     "eyeLookUpRight",     "eyeSquintLeft",
        "eyeSquintRight",   "eyeWideLeft",       "eyeWideRight",       "jawForward",
        "jawLeft",          "jawOpen",           "jawRight",           "mouthClose",
        "mouthDimpleLeft",  "mouthDimpleRight",  "mouthFrownLeft",     "mouthFrownRight",
        "mouthFunnel",      "mouthLeft",         "mouthLowerDownLeft", "mouthLowerDownRight",
        "mouthPressLeft",   "mouthPressRight",   "mouthPucker",        "mouthRight",
        "mouthRollLower",   "mouthRollUpper",    "mouthShrugLower",    "mouthShrugUpper",
        "mouthSmileLeft",   "mouthSmileRight",   "mouthStretchLeft",   "mouthStretchRight",
        "mouthUpperUpLeft", "mouthUpperUpRight", "noseSneerLeft",      "noseSneerRight",
    };
    return names;
}

MediaPipeFrame decodeMediaPipeLine(std::string_view line) {
    if (line.size() > kMaxMediaPipeLineBytes)
        throw MediaPipeError("a line of " + std::to_string(line.size()) + " bytes, over the " +
                             std::to_string(kMaxMediaPipeLineBytes) + "-byte limit");
    MediaPipeJson document;
    try {
        document = MediaPipeJson::parse(line);
    } catch (const MediaPipeJson::parse_error&) {
        throw MediaPipeError("not JSON");
    }
    if (!document.is_object()) throw MediaPipeError("not a JSON object");
    MediaPipeFrame frame;
    const MediaPipeJson* timestamp = member(document, "timestamp_ms", "timestampMs");
    if (!timestamp || !timestamp->is_number()) throw MediaPipeError("no 'timestamp_ms' number");
    frame.timestamp_ms = timestamp->get<double>();
    if (!std::isfinite(frame.timestamp_ms) || frame.timestamp_ms < 0.0)
        throw MediaPipeError("'timestamp_ms' must be a time of 0 or more");
    const MediaPipeJson* faces = member(document, "face_blendshapes", "faceBlendshapes");
    if (!faces || !faces->is_array()) throw MediaPipeError("no 'face_blendshapes' list");
    if (faces->empty()) return frame;
    const MediaPipeJson* categories = &(*faces)[0];
    if (categories->is_object()) categories = member(*categories, "categories", "categories");
    if (!categories || !categories->is_array())
        throw MediaPipeError("the first face is not a list of categories");
    std::set<std::string> seen;
    for (std::size_t i = 0; i < categories->size(); ++i) {
        const MediaPipeJson& category = (*categories)[i];
        const std::string where = "category " + std::to_string(i) + ": ";
        if (!category.is_object()) throw MediaPipeError(where + "not an object");
        const MediaPipeJson* name = member(category, "category_name", "categoryName");
        if (!name || !name->is_string()) throw MediaPipeError(where + "no 'category_name'");
        const std::string text = name->get<std::string>();
        if (!isBlendshapeName(text))
            throw MediaPipeError(where + "'" + text + "' is not a MediaPipe blendshape");
        const MediaPipeJson* score = member(category, "score", "score");
        if (!score || !score->is_number()) throw MediaPipeError(where + "no 'score' number");
        const double value = score->get<double>();
        if (!std::isfinite(value)) throw MediaPipeError(where + "the score is not finite");
        if (!seen.insert(text).second) throw MediaPipeError(where + "'" + text + "' appears twice");
        frame.scores.emplace_back(text, static_cast<float>(value));
    }
    if (frame.scores.size() != kMediaPipeBlendshapeCount)
        throw MediaPipeError("the face has " + std::to_string(frame.scores.size()) +
                             " categories; the Face Landmarker gives " +
                             std::to_string(kMediaPipeBlendshapeCount));
    frame.face = true;
    return frame;
}

facs::Expression mediaPipeExpression(const MediaPipeFrame& frame, const ArkitMapping& mapping) {
    AuAccumulator aus;
    for (const auto& [name, score] : frame.scores) addCurve(mapping, name, score, aus);
    return aus.expression();
}

StreamSource parseMediaPipeJsonl(std::istream& input, const std::string& origin,
                                 const ArkitMapping& mapping, CalibratedFilter& filter,
                                 const IngestLog& log) {
    StreamSource source;
    source.origin = origin;
    source.timed = true;
    std::string line;
    int line_number = 0;
    std::optional<double> first_ms;
    double previous_ms = 0.0;
    while (std::getline(input, line)) {
        ++line_number;
        if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
        const std::string where = origin + ":" + std::to_string(line_number) + ": ";
        MediaPipeFrame frame;
        try {
            frame = decodeMediaPipeLine(line);
        } catch (const MediaPipeError& error) {
            throw SourceError(where + error.what());
        }
        if (first_ms && frame.timestamp_ms < previous_ms)
            throw SourceError(where + "timestamp_ms " +
                              facs::formatNumber(static_cast<float>(frame.timestamp_ms)) +
                              " goes back in time");
        if (!first_ms) first_ms = frame.timestamp_ms;
        previous_ms = frame.timestamp_ms;
        if (!frame.face) {
            ++source.neutral_frames;
            continue;
        }
        SourceFrame out;
        out.packet = ingestPacket(mediaPipeExpression(frame, mapping), filter, log, origin);
        out.seconds = (frame.timestamp_ms - *first_ms) / 1000.0;
        if (out.seconds > kMaxSourceSeconds)
            throw SourceError(where + "more than " + std::to_string(kMaxSourceSeconds) +
                              " s after the first frame");
        out.line = line_number;
        source.frames.push_back(std::move(out));
    }
    if (source.frames.empty()) throw SourceError(origin + ": no frames with a face");
    return source;
}

}  // namespace facsimile::stream
