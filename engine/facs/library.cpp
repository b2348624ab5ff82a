#include "facs/library.hpp"

#include <cmath>

#include "facs/atomic_file.hpp"
#include "facs/json_support.hpp"
#include "facs/notation.hpp"

namespace facsimile::facs {

using detail::Json;

namespace {

/// Why `value` cannot drive `channel`, or "" when it can.
std::string checkActivation(const ChannelSet& channels, const std::string& channel, double value,
                            const std::string& value_text) {
    const ChannelRange* range = channels.find(channel);
    if (!range) return "not a channel of this rig";
    if (!std::isfinite(value)) return value_text + " is not a finite number";
    if (!range->contains(value))
        return value_text + " is outside " + formatNumber(range->min_value) + ".." +
               formatNumber(range->max_value);
    return {};
}

double roundForFile(float value) {
    return std::round(static_cast<double>(value) * 1e4) / 1e4;
}

}  // namespace

AuLibrary::AuLibrary(ChannelSet channels) : channels_(std::move(channels)) {}

AuLibrary AuLibrary::load(const std::filesystem::path& path, const ChannelSet& channels) {
    return parse(detail::readTextFile<LibraryError>(path), path.string(), channels);
}

AuLibrary AuLibrary::parse(std::string_view json_text, const std::string& origin,
                           const ChannelSet& channels) {
    const Json root = detail::parseJson<LibraryError>(json_text, origin);
    detail::checkHeader<LibraryError>(root, origin, kFormat, kVersion);
    detail::checkFields<LibraryError>(root, origin, "", {"format", "version", "note", "units"});
    const auto units = root.find("units");
    if (units == root.end()) throw LibraryError(origin + ": units: missing");
    if (!units->is_object())
        throw LibraryError(origin + ": " + detail::typeMessage("units", "an object", *units));

    AuLibrary library(channels);
    for (auto it = units->begin(); it != units->end(); ++it) {
        const std::string path = detail::keyPath("units", it.key());
        auto error = [&](const std::string& where, const std::string& what) {
            return LibraryError(origin + ": " + where + ": " + what);
        };
        std::string reason;
        const std::optional<AuKey> key = AuKey::parse(it.key(), &reason);
        if (!key) throw error(path, reason);
        const Json& unit = it.value();
        if (!unit.is_object())
            throw LibraryError(origin + ": " + detail::typeMessage(path, "an object", unit));
        detail::checkFields<LibraryError>(unit, origin, path, {"name", "note", "muscles"});

        AuEntry entry;
        entry.key = *key;
        entry.name = detail::optionalString<LibraryError>(unit, origin, path, "name");
        entry.note = detail::optionalString<LibraryError>(unit, origin, path, "note");
        const std::string muscles_path = detail::fieldPath(path, "muscles");
        const auto muscles = unit.find("muscles");
        if (muscles == unit.end()) throw error(muscles_path, "missing");
        if (!muscles->is_object())
            throw LibraryError(origin + ": " +
                               detail::typeMessage(muscles_path, "an object", *muscles));
        for (auto m = muscles->begin(); m != muscles->end(); ++m) {
            const std::string value_path = detail::keyPath(muscles_path, m.key());
            if (!m.value().is_number())
                throw LibraryError(origin + ": " +
                                   detail::typeMessage(value_path, "a number", m.value()));
            const double value = m.value().get<double>();
            if (std::string why = checkActivation(channels, m.key(), value, m.value().dump());
                !why.empty())
                throw error(value_path, why);
            // In the channel's range, so it fits a float; a value too small for one reads as 0.
            if (const auto activation = static_cast<float>(value); activation != 0.0f)
                entry.muscles[m.key()] = activation;
        }
        library.entries_.emplace(entry.key, std::move(entry));
    }
    return library;
}

void AuLibrary::record(const AuKey& key, const std::map<std::string, float>& muscles,
                       std::string name, std::string note) {
    if (key.empty()) throw LibraryError("cannot record an entry without an AU key");
    AuEntry entry;
    entry.key = key;
    entry.name = std::move(name);
    entry.note = std::move(note);
    for (const auto& [channel, value] : muscles) {
        if (std::string why = checkActivation(channels_, channel, value, formatNumber(value));
            !why.empty())
            throw LibraryError("AU " + key.toString() + ": " + channel + ": " + why);
        if (value != 0.0f) entry.muscles[channel] = value;
    }
    entries_[key] = std::move(entry);
}

bool AuLibrary::remove(const AuKey& key) {
    return entries_.erase(key) > 0;
}

const AuEntry* AuLibrary::find(const AuKey& key) const {
    const auto it = entries_.find(key);
    return it == entries_.end() ? nullptr : &it->second;
}

const AuEntry* AuLibrary::find(int au) const {
    if (!isFacsCode(au)) return nullptr;
    return find(AuKey(au));
}

std::vector<const AuEntry*> AuLibrary::list() const {
    std::vector<const AuEntry*> result;
    result.reserve(entries_.size());
    for (const auto& [key, entry] : entries_) result.push_back(&entry);
    return result;
}

std::vector<AuKey> AuLibrary::combinations() const {
    std::vector<AuKey> result;
    for (const auto& [key, entry] : entries_)
        if (key.isCombination()) result.push_back(key);
    return result;
}

std::string AuLibrary::toJson() const {
    Json units = Json::object();
    for (const auto& [key, entry] : entries_) {
        Json unit = Json::object();
        if (!entry.name.empty()) unit["name"] = entry.name;
        if (!entry.note.empty()) unit["note"] = entry.note;
        Json muscles = Json::object();
        for (const auto& [channel, value] : entry.muscles)
            if (const double rounded = roundForFile(value); rounded != 0.0)
                muscles[channel] = rounded;
        unit["muscles"] = std::move(muscles);
        units[key.toString()] = std::move(unit);
    }
    Json root = Json::object();
    root["format"] = kFormat;
    root["version"] = kVersion;
    root["units"] = std::move(units);
    return root.dump(2) + "\n";
}

void AuLibrary::save(const std::filesystem::path& path) const {
    try {
        writeFileAtomically(path, toJson());
    } catch (const FileWriteError& error) {
        throw LibraryError(error.what());
    }
}

}  // namespace facsimile::facs
