#include "stream/facsvatar.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "facs/au_key.hpp"
#include "stream/arkit_mapping.hpp"

namespace facsimile::stream {
namespace {

using FacsvatarJson = nlohmann::json;

/// "AU01", "AU1", "AU45" -> the code; nullopt otherwise.
std::optional<int> facsvatarCode(std::string_view key) {
    if (key.size() < 3 || key.size() > 4 || key.substr(0, 2) != "AU") return std::nullopt;
    int code = 0;
    const auto [end, error] = std::from_chars(key.data() + 2, key.data() + key.size(), code);
    if (error != std::errc() || end != key.data() + key.size()) return std::nullopt;
    return code;
}

double finiteNumber(const FacsvatarJson& value, const std::string& where) {
    if (!value.is_number()) throw FacsvatarError(where + " is not a number");
    const double number = value.get<double>();
    if (!std::isfinite(number)) throw FacsvatarError(where + " is not finite");
    return number;
}

}  // namespace

std::string facsvatarKey(int au) {
    return au < 10 ? "AU0" + std::to_string(au) : "AU" + std::to_string(au);
}

FacsvatarMessage decodeFacsvatar(std::span<const std::string> frames) {
    if (frames.size() != 3)
        throw FacsvatarError(std::to_string(frames.size()) +
                             " frames; FACSvatar sends 3 (topic, timestamp, json)");
    std::size_t bytes = 0;
    for (const std::string& frame : frames) bytes += frame.size();
    if (bytes > kMaxFacsvatarMessageBytes)
        throw FacsvatarError(std::to_string(bytes) + " bytes, over the " +
                             std::to_string(kMaxFacsvatarMessageBytes) + "-byte limit");
    FacsvatarMessage message;
    message.topic = frames[0];
    if (frames[1].empty() && frames[2].empty()) {
        message.kind = FacsvatarMessage::Kind::End;
        return message;
    }
    const std::string& stamp = frames[1];
    const auto [end, error] =
        std::from_chars(stamp.data(), stamp.data() + stamp.size(), message.ticks);
    if (stamp.empty() || error != std::errc() || end != stamp.data() + stamp.size())
        throw FacsvatarError("the timestamp frame is not decimal digits");
    FacsvatarJson document;
    try {
        document = FacsvatarJson::parse(frames[2]);
    } catch (const FacsvatarJson::parse_error&) {
        throw FacsvatarError("the json frame is not JSON");
    }
    if (!document.is_object()) throw FacsvatarError("the json frame is not a JSON object");
    if (auto confidence = document.find("confidence"); confidence != document.end())
        message.confidence = finiteNumber(*confidence, "'confidence'");
    if (message.confidence < kFacsvatarMinConfidence) {
        message.kind = FacsvatarMessage::Kind::LowConfidence;
        return message;
    }
    AuAccumulator aus;
    if (auto au_r = document.find("au_r"); au_r != document.end()) {
        if (!au_r->is_object()) throw FacsvatarError("'au_r' is not an object");
        for (const auto& [key, value] : au_r->items()) {
            const std::optional<int> code = facsvatarCode(key);
            if (!code) throw FacsvatarError("'au_r': '" + key + "' is not an AU key (AU01...)");
            if (!facs::isFacsCode(*code))
                throw FacsvatarError("'au_r': '" + key + "' is not a FACS code");
            aus.add(*code, facs::Side::Both,
                    static_cast<float>(finiteNumber(value, "'au_r'." + key)));
        }
    }
    if (auto gaze = document.find("gaze"); gaze != document.end() && gaze->is_object()) {
        // FACSvatar's bridge: x < 0 is AU 61 (eyes left), else AU 62; y >= 0 is AU 63 (up),
        // else AU 64; the angle in radians is the intensity, capped at 1.
        if (auto x = gaze->find("gaze_angle_x"); x != gaze->end()) {
            const double angle = finiteNumber(*x, "'gaze'.gaze_angle_x");
            aus.add(angle < 0 ? 61 : 62, facs::Side::Both, static_cast<float>(std::abs(angle)));
        }
        if (auto y = gaze->find("gaze_angle_y"); y != gaze->end()) {
            const double angle = finiteNumber(*y, "'gaze'.gaze_angle_y");
            aus.add(angle >= 0 ? 63 : 64, facs::Side::Both, static_cast<float>(std::abs(angle)));
        }
    }
    message.expression = aus.expression();
    return message;
}

std::array<std::string, 3> encodeFacsvatar(std::string_view topic, std::uint64_t ticks,
                                           std::int64_t frame_number, double seconds,
                                           const facs::Expression& expression,
                                           const std::set<int>& keys) {
    std::map<int, float> values;
    for (int au : keys) values[au] = 0.0f;
    for (const facs::AuActivation& unit : expression.units)
        values[unit.au] = std::max(values[unit.au], unit.intensity);
    FacsvatarJson au_r = FacsvatarJson::object();
    for (const auto& [au, value] : values) au_r[facsvatarKey(au)] = value;
    FacsvatarJson document{{"frame", frame_number},
                           {"timestamp", std::round(seconds * 1000.0) / 1000.0},
                           {"confidence", 1.0},
                           {"au_r", au_r},
                           {"timestamp_utc", ticks}};
    return {std::string(topic), std::to_string(ticks), document.dump()};
}

std::array<std::string, 3> facsvatarEnd(std::string_view topic) {
    return {std::string(topic), std::string(), std::string()};
}

}  // namespace facsimile::stream
