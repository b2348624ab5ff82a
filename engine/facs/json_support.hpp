#pragma once
// Internal helpers shared by the FACS file loaders; not part of the public API.
// JSON is read into ordered_json so that files keep their order where order matters (the
// expressions list) and duplicate keys, which nlohmann would silently collapse, are reported.

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace facsimile::facs::detail {

using Json = nlohmann::ordered_json;

/// A JSON string literal for messages and paths: "12" -> "\"12\"". Never throws: bytes that are
/// not UTF-8 (a script in Latin-1, say) are shown as U+FFFD.
inline std::string jsonQuoted(std::string_view text) {
    return Json(std::string(text)).dump(-1, ' ', false, Json::error_handler_t::replace);
}

/// A short rendering of a value for messages: 7.0, "x", {...}.
inline std::string describeValue(const Json& value) {
    if (value.is_object()) return "an object";
    if (value.is_array()) return "an array";
    std::string text = value.dump();
    if (text.size() > 40) text = text.substr(0, 37) + "...";
    return value.is_string() ? "string " + text : value.is_boolean() ? "boolean " + text : text;
}

/// `path: expected <what>, got <value>`
inline std::string typeMessage(const std::string& path, std::string_view what, const Json& value) {
    return path + ": expected " + std::string(what) + ", got " + describeValue(value);
}

/// Path of a schema field, written bare: units."12" + muscles -> units."12".muscles.
inline std::string fieldPath(const std::string& parent, std::string_view name) {
    return parent.empty() ? std::string(name) : parent + "." + std::string(name);
}

/// Path of a data key, written quoted: units + 12 -> units."12".
inline std::string keyPath(const std::string& parent, std::string_view key) {
    return parent.empty() ? jsonQuoted(key) : parent + "." + jsonQuoted(key);
}

template <class Error>
std::string readTextFile(const std::filesystem::path& path) {
    std::error_code ignored;
    if (std::filesystem::is_directory(path, ignored))
        throw Error(path.string() + ": cannot read: " + std::strerror(EISDIR));
    errno = 0;
    std::ifstream stream(path, std::ios::binary);
    if (!stream) {
        const int error = errno;
        throw Error(path.string() +
                    ": cannot open: " + (error != 0 ? std::strerror(error) : "unknown error"));
    }
    std::ostringstream contents;
    contents << stream.rdbuf();
    if (stream.bad()) throw Error(path.string() + ": read failed: " + std::strerror(errno));
    return std::move(contents).str();
}

/// Parses JSON, reporting syntax errors with nlohmann's byte position and duplicate object keys.
template <class Error>
Json parseJson(std::string_view text, const std::string& origin) {
    std::vector<std::set<std::string>> open_objects;
    std::string duplicate;
    auto track = [&](int, nlohmann::json::parse_event_t event, Json& parsed) {
        using Event = nlohmann::json::parse_event_t;
        if (event == Event::object_start) {
            open_objects.emplace_back();
        } else if (event == Event::object_end) {
            if (!open_objects.empty()) open_objects.pop_back();
        } else if (event == Event::key && !open_objects.empty() && duplicate.empty()) {
            const std::string key = parsed.get<std::string>();
            if (!open_objects.back().insert(key).second) duplicate = key;
        }
        return true;
    };
    Json root;
    try {
        root = Json::parse(text.begin(), text.end(), track);
    } catch (const nlohmann::json::parse_error& error) {
        throw Error(origin + ": invalid JSON at byte " + std::to_string(error.byte) + ": " +
                    error.what());
    } catch (const nlohmann::json::exception& error) {
        throw Error(origin + ": invalid JSON: " + error.what());
    }
    if (!duplicate.empty())
        throw Error(origin + ": key " + jsonQuoted(duplicate) + " appears twice");
    return root;
}

/// Checks the top-level object, "format" and "version". Returns the file's version.
template <class Error>
int checkHeader(const Json& root, const std::string& origin, std::string_view format,
                int supported_version) {
    if (!root.is_object())
        throw Error(origin + ": expected a JSON object at the top level, got " +
                    describeValue(root));
    const auto format_field = root.find("format");
    if (format_field == root.end())
        throw Error(origin + ": format: missing (expected " + jsonQuoted(format) + ")");
    if (!format_field->is_string() || format_field->get<std::string>() != format)
        throw Error(
            origin + ": format: " +
            (format_field->is_string() ? format_field->dump() : describeValue(*format_field)) +
            " is not " + jsonQuoted(format));
    const auto version_field = root.find("version");
    if (version_field == root.end()) throw Error(origin + ": version: missing");
    if (!version_field->is_number_integer())
        throw Error(origin + ": " + typeMessage("version", "an integer", *version_field));
    // A huge version reads as unsigned; it is simply newer than this one.
    const long long version = version_field->is_number_unsigned() &&
                                      version_field->get<unsigned long long>() > 1000000000ULL
                                  ? 1000000000LL
                                  : version_field->get<long long>();
    if (version < 1)
        throw Error(origin + ": version: " + version_field->dump() + " is not a valid version");
    if (version > supported_version)
        throw Error(origin + ": version " + version_field->dump() +
                    " was written by a newer facsimile (this one reads version " +
                    std::to_string(supported_version) + ")");
    return static_cast<int>(version);
}

/// Rejects fields other than `allowed` in an object, so that a misspelt field is not ignored.
template <class Error>
void checkFields(const Json& object, const std::string& origin, const std::string& path,
                 std::initializer_list<std::string_view> allowed) {
    for (auto it = object.begin(); it != object.end(); ++it) {
        bool known = false;
        for (std::string_view name : allowed) known = known || it.key() == name;
        if (known) continue;
        std::string list;
        for (std::string_view name : allowed) list += (list.empty() ? "" : ", ") + jsonQuoted(name);
        throw Error(origin + ": " + keyPath(path, it.key()) + ": unknown field (expected " + list +
                    ")");
    }
}

/// An optional string field; absent gives "".
template <class Error>
std::string optionalString(const Json& object, const std::string& origin, const std::string& path,
                           std::string_view name) {
    const auto field = object.find(std::string(name));
    if (field == object.end()) return {};
    if (!field->is_string())
        throw Error(origin + ": " + typeMessage(fieldPath(path, name), "a string", *field));
    return field->get<std::string>();
}

}  // namespace facsimile::facs::detail
