#include "stream/arkit_mapping.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "face/data_paths.hpp"
#include "facs/au_key.hpp"

namespace facsimile::stream {
namespace {

using MappingJson = nlohmann::json;

int mappingAuField(const MappingJson& row, const char* key, const std::string& where) {
    if (!row.contains(key) || !row[key].is_number_integer())
        throw MappingError(where + "'" + key + "' must be an AU number");
    const int au = row[key].get<int>();
    if (!facs::isFacsCode(au))
        throw MappingError(where + "'" + key + "': " + std::to_string(au) + " is not a FACS code");
    return au;
}

std::string mappingStringField(const MappingJson& row, const char* key, const std::string& where,
                               bool required) {
    if (!row.contains(key)) {
        if (required) throw MappingError(where + "'" + key + "' is missing");
        return {};
    }
    if (!row[key].is_string()) throw MappingError(where + "'" + key + "' must be a string");
    return row[key].get<std::string>();
}

}  // namespace

ArkitMapping ArkitMapping::parse(std::string_view json_text, const std::string& origin) {
    MappingJson document;
    try {
        document = MappingJson::parse(json_text);
    } catch (const MappingJson::parse_error& error) {
        throw MappingError(origin + ": not JSON: " + error.what());
    }
    if (!document.is_object() || document.value("format", "") != kFormat)
        throw MappingError(origin + ": not an ARKit mapping (\"format\" must be \"" +
                           std::string(kFormat) + "\")");
    if (!document.contains("rows") || !document["rows"].is_array())
        throw MappingError(origin + ": 'rows' must be a list");
    ArkitMapping mapping;
    for (std::size_t i = 0; i < document["rows"].size(); ++i) {
        const MappingJson& row = document["rows"][i];
        std::string where = origin + ": rows[" + std::to_string(i) + "]: ";
        if (!row.is_object()) throw MappingError(where + "must be an object");
        ArkitRow parsed;
        parsed.arkit = mappingStringField(row, "arkit", where, true);
        where = origin + ": rows[" + std::to_string(i) + "] (" + parsed.arkit + "): ";
        parsed.source = mappingStringField(row, "source", where, true);
        if (parsed.source.empty()) throw MappingError(where + "'source' must say where it is from");
        parsed.note = mappingStringField(row, "note", where, false);
        if (row.contains("positive_au")) {
            parsed.kind = ArkitRow::Kind::Rotation;
            parsed.positive_au = mappingAuField(row, "positive_au", where);
            parsed.negative_au = mappingAuField(row, "negative_au", where);
            if (!row.contains("full_degrees") || !row["full_degrees"].is_number())
                throw MappingError(where + "'full_degrees' must be a number");
            parsed.full_degrees = row["full_degrees"].get<double>();
            if (!(parsed.full_degrees > 0.0 && parsed.full_degrees <= 180.0))
                throw MappingError(where + "'full_degrees' must be in (0, 180]");
        } else if (row.contains("au") && row["au"].is_null()) {
            parsed.kind = ArkitRow::Kind::Unmapped;
        } else {
            parsed.kind = ArkitRow::Kind::Blendshape;
            parsed.au = mappingAuField(row, "au", where);
            const std::string side = mappingStringField(row, "side", where, true);
            if (side == "left")
                parsed.side = facs::Side::Left;
            else if (side == "right")
                parsed.side = facs::Side::Right;
            else if (side == "both")
                parsed.side = facs::Side::Both;
            else
                throw MappingError(where + "'side': '" + side + "' is not left, right or both");
        }
        if (!mapping.by_name_.emplace(parsed.arkit, mapping.rows_.size()).second)
            throw MappingError(where + "the curve '" + parsed.arkit + "' has a row already");
        mapping.rows_.push_back(std::move(parsed));
    }
    return mapping;
}

ArkitMapping ArkitMapping::load(const std::filesystem::path& path) {
    std::ifstream file(path, std::ios::binary);
    if (!file) throw MappingError(path.string() + ": cannot open: " + std::strerror(errno));
    std::ostringstream text;
    text << file.rdbuf();
    return parse(text.str(), path.string());
}

ArkitMapping ArkitMapping::loadShipped() {
    return load(face::dataDirectory() / "mappings" / "arkit_to_facs.json");
}

const ArkitRow* ArkitMapping::find(std::string_view arkit) const {
    const auto found = by_name_.find(std::string(arkit));
    return found == by_name_.end() ? nullptr : &rows_[found->second];
}

void AuAccumulator::add(int au, facs::Side side, float intensity) {
    if (std::isnan(intensity)) return;
    intensity = std::clamp(intensity, 0.0f, 1.0f);
    float& slot = largest_[{au, side}];
    slot = std::max(slot, intensity);
}

facs::Expression AuAccumulator::expression() const {
    auto quantised = [](float value) {
        // k / 100 is the float nearest to k hundredths, so "0.2" reads back as it is written.
        const float rounded = std::round(value * kTrackerIntensitySteps) / kTrackerIntensitySteps;
        return rounded < kTrackerIntensityFloor ? 0.0f : std::min(rounded, 1.0f);
    };
    std::map<int, std::array<float, 3>> by_au;  // both, left, right
    for (const auto& [key, value] : largest_) {
        auto& sides = by_au[key.first];
        sides[static_cast<std::size_t>(key.second)] = value;
    }
    facs::Expression expression;
    for (const auto& [au, sides] : by_au) {
        // A bilateral value counts for each side; then equal sides are written once.
        const float left = quantised(std::max(sides[0], sides[1]));
        const float right = quantised(std::max(sides[0], sides[2]));
        if (left == right) {
            if (left > 0.0f) expression.units.push_back({au, left, facs::Side::Both});
            continue;
        }
        if (left > 0.0f) expression.units.push_back({au, left, facs::Side::Left});
        if (right > 0.0f) expression.units.push_back({au, right, facs::Side::Right});
    }
    return expression;
}

void addCurve(const ArkitMapping& mapping, std::string_view arkit, float value,
              AuAccumulator& into) {
    const ArkitRow* row = mapping.find(arkit);
    if (!row || std::isnan(value)) return;
    switch (row->kind) {
        case ArkitRow::Kind::Blendshape:
            into.add(row->au, row->side, value);
            return;
        case ArkitRow::Kind::Rotation: {
            const double degrees = static_cast<double>(value) * 180.0;
            const float intensity = static_cast<float>(std::abs(degrees) / row->full_degrees);
            into.add(degrees >= 0.0 ? row->positive_au : row->negative_au, facs::Side::Both,
                     intensity);
            return;
        }
        case ArkitRow::Kind::Unmapped:
            return;
    }
}

std::vector<int> CalibratedFilter::apply(facs::Expression& expression) {
    std::vector<int> newly;
    if (!calibrated_) return newly;
    std::erase_if(expression.units, [&](const facs::AuActivation& unit) {
        if (calibrated_->count(unit.au)) return false;
        ++dropped_;
        if (reported_.insert(unit.au).second) newly.push_back(unit.au);
        return true;
    });
    return newly;
}

std::string describeDropped(const std::vector<int>& aus, std::string_view origin) {
    std::string list;
    for (std::size_t i = 0; i < aus.size(); ++i) {
        if (i > 0) list += i + 1 == aus.size() ? " and " : ", ";
        list += std::to_string(aus[i]);
    }
    return std::string(origin) + ": AU " + list + (aus.size() == 1 ? " is" : " are") +
           " not calibrated in the AU library in use: dropped from the stream";
}

std::string ingestPacket(facs::Expression expression, CalibratedFilter& filter,
                         const IngestLog& log, std::string_view origin) {
    const std::vector<int> newly = filter.apply(expression);
    if (!newly.empty() && log) log(describeDropped(newly, origin));
    return facs::formatPacket(expression);
}

}  // namespace facsimile::stream
