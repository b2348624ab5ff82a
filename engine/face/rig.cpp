#include "face/rig.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <glm/geometric.hpp>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include "face/mesh.hpp"

namespace facsimile::face {
namespace {

using nlohmann::json;

constexpr int kSupportedVersion = 1;

/// A JSON number as a float, or nullopt when it is not a number or does not fit in a float
/// (converting such a double would be undefined behaviour).
std::optional<float> asFloat(const json& value) {
    if (!value.is_number()) return std::nullopt;
    const double d = value.get<double>();
    if (!std::isfinite(d) || std::abs(d) > static_cast<double>(std::numeric_limits<float>::max()))
        return std::nullopt;
    return static_cast<float>(d);
}

/// A JSON whole number in 0..INT_MAX (a vertex index), or nullopt.
std::optional<int> asIndex(const json& value) {
    if (value.is_number_unsigned())
        return value.get<std::uint64_t>() <= static_cast<std::uint64_t>(INT_MAX)
                   ? std::optional<int>(static_cast<int>(value.get<std::uint64_t>()))
                   : std::nullopt;
    if (value.is_number_integer() && value.get<std::int64_t>() >= 0 &&
        value.get<std::int64_t>() <= INT_MAX)
        return static_cast<int>(value.get<std::int64_t>());
    return std::nullopt;
}

// Reads fields of one JSON object, naming `origin` and the path of the field in every error.
class FieldReader {
  public:
    FieldReader(const json& object, std::string origin, std::string path)
        : object_(object), origin_(std::move(origin)), path_(std::move(path)) {
        if (!object_.is_object()) fail("", "must be an object");
    }

    [[noreturn]] void fail(const std::string& field, const std::string& why) const {
        std::string where = path_;
        if (!field.empty()) where += (where.empty() ? "" : ".") + field;
        throw RigError(origin_ + ": " + where + ": " + why);
    }

    bool has(const std::string& field) const { return object_.contains(field); }

    const json& get(const std::string& field) const {
        auto it = object_.find(field);
        if (it == object_.end()) fail(field, "is missing");
        return *it;
    }

    float number(const std::string& field) const {
        const json& value = get(field);
        if (!value.is_number()) fail(field, "must be a number");
        const std::optional<float> f = asFloat(value);
        if (!f) fail(field, value.dump() + " is too large");
        return *f;
    }

    float positive(const std::string& field) const {
        float value = number(field);
        if (value <= 0) fail(field, "must be greater than 0");
        return value;
    }

    float numberOr(const std::string& field, float fallback) const {
        return has(field) ? number(field) : fallback;
    }

    std::string text(const std::string& field) const {
        const json& value = get(field);
        if (!value.is_string()) fail(field, "must be a string");
        return value.get<std::string>();
    }

    std::string textOr(const std::string& field, const std::string& fallback) const {
        return has(field) ? text(field) : fallback;
    }

    glm::vec3 vec3(const std::string& field) const {
        const json& value = get(field);
        if (!value.is_array() || value.size() != 3) fail(field, "must be an array of 3 numbers");
        glm::vec3 v{};
        for (int i = 0; i < 3; ++i) {
            if (!value[i].is_number()) fail(field, "must be an array of 3 numbers");
            const std::optional<float> f = asFloat(value[i]);
            if (!f) fail(field, value[i].dump() + " is too large");
            v[i] = *f;
        }
        return v;
    }

    /// A point in coordinates, or {"landmark": name, "offset": [dx, dy, dz]} recorded in
    /// `attachments` for Rig::place (the coordinates stay 0 until then).
    glm::vec3 point(const std::string& field,
                    std::map<std::string, Attachment>& attachments) const {
        const json& value = get(field);
        if (!value.is_object()) return vec3(field);
        FieldReader at(value, origin_, path_ + "." + field);
        Attachment a;
        a.landmark = at.text("landmark");
        if (a.landmark.empty()) at.fail("landmark", "must name a landmark");
        a.offset = at.has("offset") ? at.vec3("offset") : glm::vec3(0.0f);
        attachments[field] = a;
        return glm::vec3(0.0f);
    }

    /// A list of vertex indices, or the name of a landmark whose vertices it is (recorded in
    /// `sets` by field name for Rig::place).
    std::vector<int> indicesOrLandmark(const std::string& field,
                                       std::map<std::string, std::string>& sets) const {
        if (has(field) && get(field).is_string()) {
            sets[field] = get(field).get<std::string>();
            return {};
        }
        return indices(field);
    }

    glm::vec3 direction(const std::string& field) const {
        glm::vec3 v = vec3(field);
        float len = glm::length(v);
        if (len < 1e-6f) fail(field, "must not be the zero vector");
        return v / len;
    }

    std::vector<int> indices(const std::string& field) const {
        std::vector<int> out;
        if (!has(field)) return out;
        const json& value = get(field);
        if (!value.is_array()) fail(field, "must be an array of vertex indices");
        for (const auto& item : value) {
            const std::optional<int> index = asIndex(item);
            if (!index) fail(field, "must be an array of vertex indices (whole numbers >= 0)");
            out.push_back(*index);
        }
        return out;
    }

    /// A non-empty array of mesh part names.
    std::vector<std::string> partNames(const std::string& field) const {
        const json& parts = get(field);
        if (!parts.is_array() || parts.empty())
            fail(field, "must be a non-empty array of part names");
        std::vector<std::string> out;
        for (const json& part : parts) {
            if (!part.is_string()) fail(field, "must be a non-empty array of part names");
            out.push_back(part.get<std::string>());
        }
        return out;
    }

    const std::string& path() const { return path_; }
    const std::string& origin() const { return origin_; }

  private:
    const json& object_;
    std::string origin_;
    std::string path_;
};

ChannelKind parseKind(const FieldReader& reader) {
    std::string kind = reader.text("kind");
    if (kind == "linear") return ChannelKind::Linear;
    if (kind == "sphincter") return ChannelKind::Sphincter;
    if (kind == "sheet") return ChannelKind::Sheet;
    if (kind == "jaw") return ChannelKind::Jaw;
    if (kind == "head") return ChannelKind::Head;
    if (kind == "eyes") return ChannelKind::Eyes;
    reader.fail("kind", "'" + kind + "' is not one of linear, sphincter, sheet, jaw, head, eyes");
}

void readFalloff(const FieldReader& r, float& start, float& end) {
    start = r.positive("fall_start");
    end = r.positive("fall_end");
    if (end <= start) r.fail("fall_end", "must be greater than fall_start");
}

// Whether a curved lid slit's ends lie either side of the sphincter's centre along its major
// axis, each at least 1 mm from it (else the parabola through them is not a slit).
bool slitEndsStraddleCentre(const SphincterMuscle& m) {
    const float xs = glm::dot(m.slit_start - m.centre, m.major_axis);
    const float xe = glm::dot(m.slit_end - m.centre, m.major_axis);
    return xs * xe < 0.0f && std::abs(xs) > 0.1f && std::abs(xe) > 0.1f;
}

constexpr const char* kSlitEndsMessage =
    "the slit's ends must lie on either side of the centre along major_axis, each at least 1 mm "
    "from it";

Channel parseChannel(const json& object, const std::string& origin, std::size_t index) {
    std::string path = "channels[" + std::to_string(index) + "]";
    FieldReader r(object, origin, path);
    Channel c;
    c.name = r.text("name");
    if (c.name.empty()) r.fail("name", "must not be empty");
    FieldReader named(object, origin, "channels." + c.name);
    c.kind = parseKind(named);
    c.description = named.textOr("description", "");
    const json& range = named.get("range");
    if (!range.is_array() || range.size() != 2 || !asFloat(range[0]) || !asFloat(range[1])) {
        named.fail("range", "must be [min, max]");
    }
    c.min_value = *asFloat(range[0]);
    c.max_value = *asFloat(range[1]);
    if (!(c.min_value < c.max_value)) named.fail("range", "min must be less than max");
    if (c.min_value > 0 || c.max_value < 0) named.fail("range", "must contain 0 (the rest pose)");
    if (named.has("parts")) c.parts = named.partNames("parts");
    std::string mask = named.textOr("mask", "none");
    if (mask == "upper") {
        c.mask = MouthMask::Upper;
    } else if (mask == "lower") {
        c.mask = MouthMask::Lower;
    } else if (mask != "none") {
        named.fail("mask", "'" + mask + "' is not one of none, upper, lower");
    }

    switch (c.kind) {
        case ChannelKind::Linear: {
            auto& m = c.linear;
            m.head = named.point("head", c.attachments);
            m.tail = named.point("tail", c.attachments);
            if (c.attachments.empty() && glm::length(m.head - m.tail) < 1e-4f) {
                named.fail("head", "must differ from tail");
            }
            readFalloff(named, m.fall_start, m.fall_end);
            m.zone_degrees = named.positive("zone_degrees");
            if (m.zone_degrees >= 90) named.fail("zone_degrees", "must be less than 90");
            m.strength = named.positive("strength");
            break;
        }
        case ChannelKind::Sphincter: {
            auto& m = c.sphincter;
            std::string mode = named.text("mode");
            if (mode == "mouth") {
                m.mode = SphincterMuscle::Mode::Mouth;
            } else if (mode == "eye") {
                m.mode = SphincterMuscle::Mode::Eye;
            } else {
                named.fail("mode", "'" + mode + "' is not one of mouth, eye");
            }
            m.centre = named.point("centre", c.attachments);
            m.major_axis = named.direction("major_axis");
            m.normal = named.direction("normal");
            // Keep the frame orthonormal even when the file's axes are a little off.
            const glm::vec3 across = m.normal - glm::dot(m.normal, m.major_axis) * m.major_axis;
            if (glm::length(across) < 1e-3f)
                named.fail("normal", "must not be parallel to major_axis");
            m.normal = glm::normalize(across);
            m.semi_major = named.positive("semi_major");
            m.semi_minor = named.positive("semi_minor");
            m.depth = named.positive("depth");
            if (m.mode == SphincterMuscle::Mode::Mouth) {
                m.strength = named.positive("strength");
                if (m.strength * c.max_value > 1.0f) {
                    named.fail("strength",
                               "times the range maximum must not exceed 1 (vertices would "
                               "cross the centre)");
                }
                m.push = named.numberOr("push", 0.0f);
            } else {
                m.upper_reach = named.number("upper_reach");
                m.lower_reach = named.number("lower_reach");
                if (named.has("slit_start") || named.has("slit_end")) {
                    m.curved_slit = true;
                    m.slit_start = named.point("slit_start", c.attachments);
                    m.slit_end = named.point("slit_end", c.attachments);
                    // Points given by landmark are checked where they land (Rig::place).
                    const bool placed_later = c.attachments.count("centre") ||
                                              c.attachments.count("slit_start") ||
                                              c.attachments.count("slit_end");
                    if (!placed_later && !slitEndsStraddleCentre(m))
                        named.fail("slit_end", kSlitEndsMessage);
                }
            }
            break;
        }
        case ChannelKind::Sheet: {
            auto& m = c.sheet;
            m.origin = named.point("origin", c.attachments);
            m.edge = named.point("edge", c.attachments);
            if (c.attachments.empty() && glm::length(m.edge - m.origin) < 1e-4f) {
                named.fail("edge", "must differ from origin");
            }
            m.pull = named.direction("pull");
            readFalloff(named, m.fall_start, m.fall_end);
            m.depth = named.positive("depth");
            m.strength = named.positive("strength");
            break;
        }
        case ChannelKind::Jaw: {
            auto& m = c.jaw;
            m.pivot = named.point("pivot", c.attachments);
            m.axis = named.direction("axis");
            m.max_degrees = named.positive("max_degrees");
            m.lip_corner_x = named.positive("lip_corner_x");
            m.lip_ramp = named.positive("lip_ramp");
            m.cheek_ramp = named.positive("cheek_ramp");
            m.corner_blend = named.has("corner_blend") ? named.positive("corner_blend") : 2.0f;
            m.corner_weight = named.numberOr("corner_weight", 0.0f);
            if (!(m.corner_weight >= 0.0f && m.corner_weight <= 1.0f))
                named.fail("corner_weight", "must be within 0..1");
            m.corner_radius = named.has("corner_radius") ? named.positive("corner_radius") : 0.0f;
            m.fade_start_x = named.positive("fade_start_x");
            m.fade_end_x = named.positive("fade_end_x");
            if (m.fade_end_x <= m.fade_start_x)
                named.fail("fade_end_x", "must be greater than fade_start_x");
            const json& line = named.get("mouth_line");
            if (line.is_string()) {
                c.landmark_sets["mouth_line"] = line.get<std::string>();
            } else if (!line.is_array() || line.size() < 2) {
                named.fail("mouth_line", "must be an array of at least 2 [x, y] points");
            }
            for (const auto& point : line.is_array() ? line : json::array()) {
                if (!point.is_array() || point.size() != 2 || !asFloat(point[0]) ||
                    !asFloat(point[1])) {
                    named.fail("mouth_line", "must be an array of at least 2 [x, y] points");
                }
                float x = *asFloat(point[0]);
                if (!m.mouth_line_x.empty() && x <= m.mouth_line_x.back()) {
                    named.fail("mouth_line", "x must increase from point to point");
                }
                m.mouth_line_x.push_back(x);
                m.mouth_line_y.push_back(*asFloat(point[1]));
            }
            m.follow_vertices = named.indicesOrLandmark("follow_vertices", c.landmark_sets);
            m.anchor_vertices = named.indicesOrLandmark("anchor_vertices", c.landmark_sets);
            if (named.has("part_weights")) {
                const json& weights = named.get("part_weights");
                if (!weights.is_object())
                    named.fail("part_weights", "must map part names to weights");
                for (auto it = weights.begin(); it != weights.end(); ++it) {
                    if (!it.value().is_number())
                        named.fail("part_weights." + it.key(), "must be a number");
                    const float w = asFloat(it.value()).value_or(-1.0f);
                    if (!(w >= 0 && w <= 1))
                        named.fail("part_weights." + it.key(), "must be within 0..1");
                    m.part_weights[it.key()] = w;
                }
            }
            break;
        }
        case ChannelKind::Head:
        case ChannelKind::Eyes: {
            const std::string axis = named.text("motion");
            const bool eyes = c.kind == ChannelKind::Eyes;
            if (axis == "yaw") {
                c.motion.axis = RigidMotion::Axis::Yaw;
            } else if (axis == "pitch") {
                c.motion.axis = RigidMotion::Axis::Pitch;
            } else if (axis == "roll" && !eyes) {
                c.motion.axis = RigidMotion::Axis::Roll;
            } else if (axis == "forward" && !eyes) {
                c.motion.axis = RigidMotion::Axis::Forward;
            } else {
                named.fail("motion", "'" + axis + "' is not one of " +
                                         (eyes ? "yaw, pitch" : "yaw, pitch, roll, forward"));
            }
            c.motion.amount = named.number("amount");
            const bool forward = c.motion.axis == RigidMotion::Axis::Forward;
            if (c.motion.amount == 0.0f || std::abs(c.motion.amount) > (forward ? 20.0f : 90.0f))
                named.fail("amount", forward ? "must be non-zero cm within -20..20"
                                             : "must be non-zero degrees within -90..90");
            if (c.min_value < 0.0f) named.fail("range", "must not go below 0 (the rest pose)");
            break;
        }
    }
    return c;
}

HeadMotion parseHeadMotion(const json& object, const std::string& origin) {
    FieldReader r(object, origin, "head_motion");
    HeadMotion m;
    m.present = true;
    m.head_pivot = r.point("head_pivot", m.attachments);
    m.neck_pivot = r.point("neck_pivot", m.attachments);
    m.blend_axis = r.direction("head_blend_axis");
    m.neck_share = r.number("neck_share");
    if (!(m.neck_share >= 0.0f && m.neck_share < 1.0f))
        r.fail("neck_share", "must be within 0..1 (1 would leave the head joint nothing)");
    auto range = [&](const std::string& field, float& start, float& end) {
        const json& value = r.get(field);
        if (!value.is_array() || value.size() != 2 || !asFloat(value[0]) || !asFloat(value[1]))
            r.fail(field, "must be [start, end] in cm");
        start = *asFloat(value[0]);
        end = *asFloat(value[1]);
        if (!(end > start)) r.fail(field, "end must be greater than start");
    };
    range("head_blend", m.head_blend_start, m.head_blend_end);
    range("neck_blend", m.neck_blend_start, m.neck_blend_end);
    return m;
}

EyeMotion parseEyeMotion(const json& object, const std::string& origin) {
    FieldReader r(object, origin, "eye_motion");
    EyeMotion m;
    const json& eyes = r.get("eyes");
    if (!eyes.is_array() || eyes.empty() || eyes.size() > 2)
        r.fail("eyes", "must be an array of one or two eyes");
    for (std::size_t i = 0; i < eyes.size(); ++i) {
        FieldReader eye(eyes[i], origin, "eye_motion.eyes[" + std::to_string(i) + "]");
        EyeOfMotion e;
        e.part = eye.text("part");
        e.inner_corner = eye.text("inner_corner");
        e.outer_corner = eye.text("outer_corner");
        e.upper_lid = eye.text("upper_lid");
        e.lower_lid = eye.text("lower_lid");
        m.eyes.push_back(std::move(e));
    }
    m.lid_parts =
        r.has("lid_parts") ? r.partNames("lid_parts") : std::vector{r.textOr("lid_part", "skin")};
    auto fraction = [&](const std::string& field, float fallback) {
        const float value = r.numberOr(field, fallback);
        if (!(value >= 0.0f && value <= 1.0f)) r.fail(field, "must be within 0..1");
        return value;
    };
    m.upper_lid_follow = fraction("upper_lid_follow", m.upper_lid_follow);
    m.lower_lid_follow = fraction("lower_lid_follow", m.lower_lid_follow);
    if (m.lower_lid_follow > m.upper_lid_follow)
        r.fail("lower_lid_follow", "must not exceed upper_lid_follow (the lids would part)");
    m.lid_reach_above = r.positive("lid_reach_above");
    m.lid_reach_below = r.positive("lid_reach_below");
    return m;
}

}  // namespace

// Reads "wrinkles": {"textures": [...], "depth": cm, "layers": [{"name", "texture", "component",
// "drivers": {channel: gain}}]}. Needs the rig's channels, so it runs after they are read.
namespace {
Wrinkles parseWrinkles(const json& object, const std::string& origin, const Rig& rig) {
    FieldReader top(object, origin, "wrinkles");
    Wrinkles wrinkles;
    const json& textures = top.get("textures");
    if (!textures.is_array() || textures.empty() || textures.size() > 2) {
        top.fail("textures", "must be an array of 1 or 2 file names");
    }
    for (const auto& t : textures) {
        if (!t.is_string() || t.get<std::string>().empty())
            top.fail("textures", "must hold file names");
        wrinkles.textures.push_back(t.get<std::string>());
    }
    wrinkles.depth = top.positive("depth");
    const json& layers = top.get("layers");
    if (!layers.is_array() || layers.size() > Wrinkles::kMaxLayers) {
        top.fail("layers",
                 "must be an array of at most " + std::to_string(Wrinkles::kMaxLayers) + " layers");
    }
    for (std::size_t i = 0; i < layers.size(); ++i) {
        FieldReader layer(layers[i], origin, "wrinkles.layers[" + std::to_string(i) + "]");
        WrinkleLayer w;
        w.name = layer.text("name");
        const float texture = layer.number("texture");
        const float component = layer.number("component");
        if (texture != std::floor(texture) || texture < 0 ||
            texture >= static_cast<float>(wrinkles.textures.size())) {
            layer.fail("texture", "must index wrinkles.textures");
        }
        if (component != std::floor(component) || component < 0 || component > 3) {
            layer.fail("component", "must be 0, 1, 2 or 3 (r, g, b, a)");
        }
        w.texture = static_cast<int>(texture);
        w.component = static_cast<int>(component);
        const json& drivers = layer.get("drivers");
        if (!drivers.is_object() || drivers.empty())
            layer.fail("drivers", "must map channel names to gains");
        for (auto it = drivers.begin(); it != drivers.end(); ++it) {
            if (!it.value().is_number()) layer.fail("drivers." + it.key(), "must be a number");
            const float gain = asFloat(it.value()).value_or(-1.0f);
            if (!(gain > 0.0f && gain <= 10.0f))
                layer.fail("drivers." + it.key(), "must be within 0..10");
            auto left = rig.channelIndex("Left_" + it.key());
            auto right = rig.channelIndex("Right_" + it.key());
            auto both = rig.channelIndex(it.key());
            if (left && right) {
                w.left.emplace_back(*left, gain);
                w.right.emplace_back(*right, gain);
            } else if (both) {
                w.left.emplace_back(*both, gain);
                w.right.emplace_back(*both, gain);
            } else {
                layer.fail("drivers." + it.key(),
                           "is not a channel of this rig (nor Left_/Right_ of one)");
            }
        }
        wrinkles.layers.push_back(std::move(w));
    }
    return wrinkles;
}
}  // namespace

std::vector<float> Rig::wrinkleWeights(std::span<const float> activations) const {
    if (activations.size() != channels_.size()) {
        throw std::invalid_argument("wrinkle weights: " + std::to_string(activations.size()) +
                                    " activations for " + std::to_string(channels_.size()) +
                                    " channels");
    }
    std::vector<float> weights;
    weights.reserve(2 * wrinkles_.layers.size());
    auto sum = [&](const std::vector<std::pair<std::size_t, float>>& drivers) {
        float total = 0.0f;
        for (const auto& [channel, gain] : drivers) total += gain * activations[channel];
        return std::clamp(total, 0.0f, 1.0f);
    };
    for (const auto& layer : wrinkles_.layers) {
        weights.push_back(sum(layer.left));
        weights.push_back(sum(layer.right));
    }
    return weights;
}

std::string_view kindName(ChannelKind kind) {
    switch (kind) {
        case ChannelKind::Linear:
            return "linear";
        case ChannelKind::Sphincter:
            return "sphincter";
        case ChannelKind::Sheet:
            return "sheet";
        case ChannelKind::Jaw:
            return "jaw";
        case ChannelKind::Head:
            return "head";
        case ChannelKind::Eyes:
            return "eyes";
    }
    return "unknown";
}

std::string_view axisName(RigidMotion::Axis axis) {
    switch (axis) {
        case RigidMotion::Axis::Yaw:
            return "yaw";
        case RigidMotion::Axis::Pitch:
            return "pitch";
        case RigidMotion::Axis::Roll:
            return "roll";
        case RigidMotion::Axis::Forward:
            return "forward";
    }
    return "unknown";
}

namespace {
json readJsonFile(const std::filesystem::path& path, const std::string& what) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw RigError(path.string() + ": cannot open the " + what);
    std::ostringstream text;
    text << in.rdbuf();
    try {
        return json::parse(text.str());
    } catch (const json::exception& e) {
        throw RigError(path.string() + ": not valid JSON: " + e.what());
    }
}
}  // namespace

Rig Rig::load(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw RigError(path.string() + ": cannot open the rig file");
    std::ostringstream text;
    text << in.rdbuf();
    Rig rig = parse(text.str(), path.string());
    if (!rig.landmark_file_.empty()) {
        const std::filesystem::path file = path.parent_path() / rig.landmark_file_;
        const json document = readJsonFile(file, "landmark file");
        FieldReader top(document, file.string(), "");
        if (top.text("format") != "facsimile.landmarks")
            top.fail("format", "must be \"facsimile.landmarks\"");
        const json& version = top.get("version");
        if (!version.is_number_integer() || version.get<std::int64_t>() != 1) {
            top.fail("version", "must be 1 (this facsimile reads version 1)");
        }
        rig.readLandmarks(top.get("landmarks"), file.string(), "landmarks");
    }
    return rig;
}

void Rig::readLandmarks(const json& landmarks, const std::string& origin,
                        const std::string& field) {
    if (!landmarks.is_object()) {
        throw RigError(origin + ": " + field + ": must map names to vertex indices");
    }
    for (auto it = landmarks.begin(); it != landmarks.end(); ++it) {
        const std::string where = origin + ": " + field + "." + it.key();
        std::vector<int> vertices;
        if (it.value().is_array()) {
            for (const auto& item : it.value()) {
                const std::optional<int> index = asIndex(item);
                if (!index)
                    throw RigError(where + ": must hold vertex indices (whole numbers >= 0)");
                vertices.push_back(*index);
            }
            if (vertices.empty()) throw RigError(where + ": must hold at least one vertex index");
        } else {
            const std::optional<int> index = asIndex(it.value());
            if (!index)
                throw RigError(where +
                               ": must be a vertex index (a whole number >= 0) or a list of them");
            vertices.push_back(*index);
        }
        landmarks_[it.key()] = vertices.front();
        landmark_sets_[it.key()] = std::move(vertices);
    }
}

void Rig::place(const Mesh& mesh) {
    if (unplaced_.empty()) return;  // nothing given by landmark
    channels_ = unplaced_;
    head_motion_ = unplaced_head_motion_;
    eye_motion_ = unplaced_eye_motion_;
    auto vertexOf = [&](int v, const std::string& where) -> const glm::vec3& {
        if (v < 0 || static_cast<std::size_t>(v) >= mesh.vertexCount()) {
            throw RigError(where + ": vertex " + std::to_string(v) + " is outside the mesh (" +
                           std::to_string(mesh.vertexCount()) + " vertices)");
        }
        return mesh.positions[static_cast<std::size_t>(v)];
    };
    auto setOf = [&](const std::string& name, const std::string& where) -> const std::vector<int>& {
        auto it = landmark_sets_.find(name);
        if (it == landmark_sets_.end()) {
            throw RigError(where + ": no landmark named '" + name + "'" +
                           (landmark_file_.empty() ? std::string() : " in " + landmark_file_));
        }
        return it->second;
    };
    auto position = [&](const std::string& name, const std::string& where) {
        glm::vec3 sum{0.0f};
        const auto& set = setOf(name, where);
        for (int v : set) sum += vertexOf(v, where);
        return sum / static_cast<float>(set.size());
    };
    float scale = 1.0f;
    if (scale_landmarks_.size() == 2 && reference_span_ > 0.0f) {
        const float span = glm::distance(position(scale_landmarks_[0], "scale_landmarks"),
                                         position(scale_landmarks_[1], "scale_landmarks"));
        if (!(span > 1e-4f))
            throw RigError("scale_landmarks: the two landmarks coincide on this mesh");
        scale = span / reference_span_;
    }
    for (Channel& c : channels_) {
        const std::string where = "channels." + c.name;
        for (const auto& [field, at] : c.attachments) {
            const glm::vec3 p = position(at.landmark, where + "." + field) + at.offset * scale;
            if (field == "tail")
                c.linear.tail = p;
            else if (field == "head")
                c.linear.head = p;
            else if (field == "centre")
                c.sphincter.centre = p;
            else if (field == "slit_start")
                c.sphincter.slit_start = p;
            else if (field == "slit_end")
                c.sphincter.slit_end = p;
            else if (field == "origin")
                c.sheet.origin = p;
            else if (field == "edge")
                c.sheet.edge = p;
            else if (field == "pivot")
                c.jaw.pivot = p;
        }
        for (const auto& [field, name] : c.landmark_sets) {
            const auto& set = setOf(name, where + "." + field);
            if (field == "follow_vertices")
                c.jaw.follow_vertices = set;
            else if (field == "anchor_vertices")
                c.jaw.anchor_vertices = set;
            else if (field == "mouth_line") {
                // The closed mouth line as y(|x|) from the landmark's vertices on one side.
                std::vector<std::pair<float, float>> line;
                for (int v : set) {
                    const glm::vec3& q = vertexOf(v, where + ".mouth_line");
                    line.emplace_back(std::abs(q.x), q.y);
                }
                std::sort(line.begin(), line.end());
                c.jaw.mouth_line_x.clear();
                c.jaw.mouth_line_y.clear();
                for (const auto& [x, y] : line) {
                    if (!c.jaw.mouth_line_x.empty() && x <= c.jaw.mouth_line_x.back() + 1e-4f)
                        continue;
                    c.jaw.mouth_line_x.push_back(x);
                    c.jaw.mouth_line_y.push_back(y);
                }
                if (c.jaw.mouth_line_x.size() < 2) {
                    throw RigError(where + ".mouth_line: landmark '" + name +
                                   "' gives fewer than 2 points");
                }
            }
        }
        if (scale != 1.0f && c.motion.axis == RigidMotion::Axis::Forward) c.motion.amount *= scale;
        if (scale != 1.0f) {
            for (float* length :
                 {&c.linear.fall_start,    &c.linear.fall_end,       &c.linear.strength,
                  &c.sphincter.semi_major, &c.sphincter.semi_minor,  &c.sphincter.depth,
                  &c.sphincter.push,       &c.sphincter.upper_reach, &c.sphincter.lower_reach,
                  &c.sheet.fall_start,     &c.sheet.fall_end,        &c.sheet.depth,
                  &c.sheet.strength,       &c.jaw.lip_corner_x,      &c.jaw.lip_ramp,
                  &c.jaw.cheek_ramp,       &c.jaw.corner_blend,      &c.jaw.corner_radius,
                  &c.jaw.fade_start_x,     &c.jaw.fade_end_x}) {
                *length *= scale;
            }
        }
        if (c.kind == ChannelKind::Linear && glm::length(c.linear.head - c.linear.tail) < 1e-4f) {
            throw RigError(where + ".head: lands on its tail on this mesh");
        }
        if (c.kind == ChannelKind::Sheet && glm::length(c.sheet.edge - c.sheet.origin) < 1e-4f) {
            throw RigError(where + ".edge: lands on its origin on this mesh");
        }
        if (c.kind == ChannelKind::Sphincter && c.sphincter.curved_slit &&
            !slitEndsStraddleCentre(c.sphincter)) {
            throw RigError(where + ".slit_end: " + kSlitEndsMessage + ", on this mesh");
        }
    }
    for (const auto& [field, at] : head_motion_.attachments) {
        const glm::vec3 p = position(at.landmark, "head_motion." + field) + at.offset * scale;
        (field == "head_pivot" ? head_motion_.head_pivot : head_motion_.neck_pivot) = p;
    }
    for (float* length : {&head_motion_.head_blend_start, &head_motion_.head_blend_end,
                          &head_motion_.neck_blend_start, &head_motion_.neck_blend_end,
                          &eye_motion_.lid_reach_above, &eye_motion_.lid_reach_below}) {
        *length *= scale;
    }
    for (const EyeOfMotion& eye : eye_motion_.eyes) {
        for (const std::string* name :
             {&eye.inner_corner, &eye.outer_corner, &eye.upper_lid, &eye.lower_lid}) {
            setOf(*name, "eye_motion." + eye.part);
        }
    }
    followers_.radius = unplaced_followers_radius_ * scale;
    scale_ = scale;
    placed_ = true;
}

Rig Rig::parse(std::string_view json_text, const std::string& origin) {
    json document;
    try {
        document = json::parse(json_text);
    } catch (const json::parse_error& e) {
        throw RigError(origin + ": not valid JSON at byte " + std::to_string(e.byte) + ": " +
                       e.what());
    } catch (const json::exception& e) {
        // A number too large for a double ("1e400") is out_of_range, not a parse_error.
        throw RigError(origin + ": not valid JSON: " + e.what());
    }
    FieldReader top(document, origin, "");
    if (top.text("format") != "facsimile.rig") top.fail("format", "must be \"facsimile.rig\"");
    const json& version = top.get("version");
    if (!version.is_number_integer()) top.fail("version", "must be a whole number");
    if (version.is_number_unsigned() ? version.get<std::uint64_t>() > kSupportedVersion
                                     : version.get<std::int64_t>() > kSupportedVersion) {
        top.fail("version", version.dump() +
                                " was written by a newer facsimile (this one reads up to " +
                                std::to_string(kSupportedVersion) + ")");
    }
    if (version.get<std::int64_t>() < 1)
        top.fail("version", version.dump() + " is not a valid version");
    const json& channels = top.get("channels");
    if (!channels.is_array() || channels.empty()) top.fail("channels", "must be a non-empty array");
    Rig rig;
    rig.mesh_file_ = top.textOr("mesh", "face.obj");
    std::set<std::string> names;
    for (std::size_t i = 0; i < channels.size(); ++i) {
        Channel channel = parseChannel(channels[i], origin, i);
        if (!names.insert(channel.name).second) {
            throw RigError(origin + ": channels." + channel.name + ": the name is used twice");
        }
        rig.channels_.push_back(std::move(channel));
    }
    if (top.has("followers")) {
        FieldReader followers(top.get("followers"), origin, "followers");
        const json& parts = followers.get("parts");
        if (!parts.is_array()) followers.fail("parts", "must be an array of part names");
        for (const auto& part : parts) {
            if (!part.is_string()) followers.fail("parts", "must be an array of part names");
            rig.followers_.parts.push_back(part.get<std::string>());
        }
        rig.followers_.anchor_part = followers.textOr("anchor_part", "skin");
        rig.followers_.radius = followers.positive("radius");
    }
    if (top.has("wrinkles")) rig.wrinkles_ = parseWrinkles(top.get("wrinkles"), origin, rig);
    if (top.has("head_motion")) rig.head_motion_ = parseHeadMotion(top.get("head_motion"), origin);
    if (top.has("eye_motion")) rig.eye_motion_ = parseEyeMotion(top.get("eye_motion"), origin);
    if (top.has("landmarks")) rig.readLandmarks(top.get("landmarks"), origin, "landmarks");
    rig.landmark_file_ = top.textOr("landmark_file", "");
    if (top.has("scale_landmarks")) {
        const json& names = top.get("scale_landmarks");
        if (!names.is_array() || names.size() != 2 || !names[0].is_string() ||
            !names[1].is_string()) {
            top.fail("scale_landmarks", "must be an array of two landmark names");
        }
        rig.scale_landmarks_ = {names[0].get<std::string>(), names[1].get<std::string>()};
        rig.reference_span_ = top.positive("reference_span");
    }
    for (const Channel& c : rig.channels_) {
        if (!c.attachments.empty() || !c.landmark_sets.empty()) rig.placed_ = false;
    }
    // Eye landmarks are looked up when placed, so a rig with eyes is placed like one with
    // attachments.
    if (!rig.head_motion_.attachments.empty() || !rig.eye_motion_.eyes.empty()) rig.placed_ = false;
    if (!rig.placed_ || !rig.scale_landmarks_.empty()) rig.unplaced_ = rig.channels_;
    rig.unplaced_followers_radius_ = rig.followers_.radius;
    rig.unplaced_head_motion_ = rig.head_motion_;
    rig.unplaced_eye_motion_ = rig.eye_motion_;
    return rig;
}

std::optional<std::size_t> Rig::channelIndex(std::string_view name) const {
    for (std::size_t i = 0; i < channels_.size(); ++i) {
        if (channels_[i].name == name) return i;
    }
    return std::nullopt;
}

int Rig::landmark(std::string_view name) const {
    auto it = landmarks_.find(std::string(name));
    if (it == landmarks_.end())
        throw std::out_of_range("the rig has no landmark '" + std::string(name) + "'");
    return it->second;
}

void Rig::validateAgainst(const Mesh& mesh) const {
    if (!placed_)
        throw RigError("the rig gives points by landmark and has not been placed on this mesh");
    auto check = [&](int vertex, const std::string& where) {
        if (vertex < 0 || static_cast<std::size_t>(vertex) >= mesh.vertexCount()) {
            throw RigError(where + ": vertex " + std::to_string(vertex) + " is outside the mesh (" +
                           std::to_string(mesh.vertexCount()) + " vertices)");
        }
    };
    for (const auto& [name, vertices] : landmark_sets_) {
        for (int vertex : vertices) check(vertex, "landmarks." + name);
    }
    for (const auto& part : followers_.parts) {
        if (!mesh.partIndex(part))
            throw RigError("followers.parts: the mesh has no part '" + part + "'");
    }
    if (!followers_.parts.empty() && !mesh.partIndex(followers_.anchor_part)) {
        throw RigError("followers.anchor_part: the mesh has no part '" + followers_.anchor_part +
                       "'");
    }
    for (const EyeOfMotion& eye : eye_motion_.eyes) {
        if (!mesh.partIndex(eye.part))
            throw RigError("eye_motion.eyes: the mesh has no part '" + eye.part + "'");
    }
    if (!eye_motion_.eyes.empty()) {
        for (const std::string& part : eye_motion_.lid_parts) {
            if (!mesh.partIndex(part))
                throw RigError("eye_motion.lid_parts: the mesh has no part '" + part + "'");
        }
    }
    for (const auto& c : channels_) {
        for (const auto& part : c.parts) {
            if (!mesh.partIndex(part)) {
                throw RigError("channels." + c.name + ".parts: the mesh has no part '" + part +
                               "'");
            }
        }
        for (int v : c.jaw.follow_vertices) check(v, "channels." + c.name + ".follow_vertices");
        for (int v : c.jaw.anchor_vertices) check(v, "channels." + c.name + ".anchor_vertices");
        for (const auto& [part, weight] : c.jaw.part_weights) {
            (void)weight;
            if (!mesh.partIndex(part)) {
                throw RigError("channels." + c.name + ".part_weights: the mesh has no part '" +
                               part + "'");
            }
        }
    }
}

}  // namespace facsimile::face
