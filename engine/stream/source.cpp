#include "stream/source.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <system_error>

#include "facs/au_key.hpp"
#include "facs/expressions.hpp"
#include "facs/notation.hpp"
#include "stream/protocol.hpp"

namespace facsimile::stream {
namespace {

bool isScriptSpace(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

std::string_view trim(std::string_view text) {
    while (!text.empty() && isScriptSpace(text.front())) text.remove_prefix(1);
    while (!text.empty() && isScriptSpace(text.back())) text.remove_suffix(1);
    return text;
}

std::string_view withoutByteOrderMark(std::string_view line) {
    if (line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);
    return line;
}

std::vector<std::string_view> splitFields(std::string_view line) {
    std::vector<std::string_view> fields;
    std::size_t start = 0;
    while (true) {
        const std::size_t comma = line.find(',', start);
        fields.push_back(trim(line.substr(
            start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
        if (comma == std::string_view::npos) break;
        start = comma + 1;
    }
    return fields;
}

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

std::optional<double> parseNumber(std::string_view text) {
    double value = 0;
    auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc() || ptr != text.data() + text.size() || text.empty() ||
        !std::isfinite(value))
        return std::nullopt;
    return value;
}

std::string at(const std::string& origin, int line) {
    return origin + ":" + std::to_string(line) + ": ";
}

void checkPacketSize(const std::string& packet, const std::string& where) {
    if (packet.size() > kMaxPacketBytes)
        throw SourceError(where + "the packet would be " + std::to_string(packet.size()) +
                          " bytes, over the protocol's " + std::to_string(kMaxPacketBytes) +
                          "-byte limit");
}

std::string fixed(double value, int decimals) {
    std::ostringstream out;
    out.setf(std::ios::fixed);
    out.precision(decimals);
    out << value;
    return out.str();
}

}  // namespace

std::size_t StreamSource::totalBytes() const {
    std::size_t bytes = 0;
    for (const SourceFrame& frame : frames) bytes += frame.packet.size();
    return bytes;
}

double StreamSource::durationSeconds() const {
    if (!timed || frames.empty()) return 0.0;
    return frames.back().seconds - frames.front().seconds;
}

std::string StreamSource::describe() const {
    std::string text = origin + ": " + std::to_string(frames.size());
    if (kind == SourceKind::OpenFace) {
        const double duration = durationSeconds();
        text += " frames over " + fixed(duration, 2) + " s (OpenFace CSV";
        if (duration > 0 && frames.size() > 1)
            text += ", " + fixed(static_cast<double>(frames.size() - 1) / duration, 1) + " fps";
        if (neutral_frames > 0) text += ", " + std::to_string(neutral_frames) + " without a face";
        text += ")";
    } else {
        text += frames.size() == 1 ? " packet (script)" : " packets (script)";
    }
    return text + ", " + std::to_string(totalBytes()) + " bytes";
}

StreamSource parseScript(std::string_view text, const std::string& origin,
                         const facs::ExpressionSet* names) {
    StreamSource source;
    source.origin = origin;
    source.kind = SourceKind::Script;
    int line_number = 0;
    std::size_t start = 0;
    while (start <= text.size()) {
        const std::size_t newline = text.find('\n', start);
        std::string_view line = text.substr(
            start, newline == std::string_view::npos ? std::string_view::npos : newline - start);
        start = newline == std::string_view::npos ? text.size() + 1 : newline + 1;
        ++line_number;
        if (const std::size_t hash = line.find('#'); hash != std::string_view::npos)
            line = line.substr(0, hash);
        const std::string_view content = trim(line);
        if (content.empty()) continue;
        const std::size_t column = static_cast<std::size_t>(content.data() - line.data());
        facs::Expression expression;
        try {
            expression = names ? names->resolve(content) : facs::parseExpression(content);
        } catch (const facs::NotationError& error) {
            throw SourceError(origin + ":" + std::to_string(line_number) + ":" +
                              std::to_string(column + error.position() + 1) + ": " +
                              error.reason() + " (in '" + std::string(content) + "')");
        }
        SourceFrame frame;
        frame.packet = facs::formatPacket(expression);
        frame.line = line_number;
        checkPacketSize(frame.packet, at(origin, line_number));
        source.frames.push_back(std::move(frame));
    }
    if (source.frames.empty())
        throw SourceError(origin + ": no expressions (only comments and blank lines)");
    return source;
}

bool isOpenFaceHeader(std::string_view header_line) {
    bool has_timestamp = false;
    bool has_intensity = false;
    for (std::string_view field : splitFields(withoutByteOrderMark(header_line))) {
        if (field == "timestamp") has_timestamp = true;
        if (intensityColumnCode(field)) has_intensity = true;
    }
    return has_timestamp && has_intensity;
}

StreamSource parseOpenFaceCsv(std::istream& input, const std::string& origin) {
    StreamSource source;
    source.origin = origin;
    source.kind = SourceKind::OpenFace;
    source.timed = true;

    std::string line;
    int line_number = 0;
    // The header: the first line that is not blank.
    while (std::getline(input, line)) {
        ++line_number;
        if (!trim(line).empty()) break;
    }
    if (trim(line).empty()) throw SourceError(origin + ": empty file, no OpenFace header");
    const std::vector<std::string> header = [&] {
        std::vector<std::string> names;
        for (std::string_view field : splitFields(withoutByteOrderMark(line)))
            names.emplace_back(field);
        return names;
    }();
    const int header_line = line_number;

    std::optional<std::size_t> timestamp_column;
    std::optional<std::size_t> success_column;
    struct AuColumn {
        int au;
        std::size_t index;
    };
    std::vector<AuColumn> au_columns;
    for (std::size_t i = 0; i < header.size(); ++i) {
        if (header[i] == "timestamp") timestamp_column = i;
        if (header[i] == "success") success_column = i;
        const std::optional<int> code = intensityColumnCode(header[i]);
        if (!code) continue;
        if (!facs::isFacsCode(*code))
            throw SourceError(at(origin, header_line) + "column '" + header[i] + "': AU " +
                              std::to_string(*code) + " is not a FACS code");
        for (const AuColumn& earlier : au_columns)
            if (earlier.au == *code)
                throw SourceError(at(origin, header_line) + "column '" + header[i] +
                                  "' repeats AU " + std::to_string(*code));
        au_columns.push_back({*code, i});
    }
    if (!timestamp_column)
        throw SourceError(at(origin, header_line) +
                          "not an OpenFace CSV: the header has no 'timestamp' column");
    if (au_columns.empty())
        throw SourceError(
            at(origin, header_line) +
            "not an OpenFace CSV: the header has no AU intensity columns (AU01_r...)");
    std::sort(au_columns.begin(), au_columns.end(),
              [](const AuColumn& a, const AuColumn& b) { return a.au < b.au; });

    std::optional<double> first_timestamp;
    double previous_timestamp = 0.0;
    while (std::getline(input, line)) {
        ++line_number;
        if (trim(line).empty()) continue;
        const std::vector<std::string_view> fields = splitFields(line);
        if (fields.size() != header.size())
            throw SourceError(at(origin, line_number) + std::to_string(fields.size()) +
                              " fields where the header has " + std::to_string(header.size()) +
                              (fields.size() < header.size() ? " (is the file truncated?)" : ""));
        auto number = [&](std::size_t column) {
            const std::optional<double> value = parseNumber(fields[column]);
            if (!value)
                throw SourceError(at(origin, line_number) + "column '" + header[column] + "': '" +
                                  std::string(fields[column]) + "' is not a number");
            return *value;
        };
        const double timestamp = number(*timestamp_column);
        if (first_timestamp && timestamp < previous_timestamp)
            throw SourceError(at(origin, line_number) + "timestamp " +
                              std::string(fields[*timestamp_column]) +
                              " goes back in time (the previous frame is at " +
                              fixed(previous_timestamp, 3) + ")");
        if (!first_timestamp) first_timestamp = timestamp;
        if (timestamp - *first_timestamp > kMaxSourceSeconds)
            throw SourceError(at(origin, line_number) + "timestamp " +
                              std::string(fields[*timestamp_column]) + " is more than " +
                              fixed(kMaxSourceSeconds, 0) + " s after the first frame's");
        previous_timestamp = timestamp;

        facs::Expression expression;
        const bool face_found = !success_column || number(*success_column) != 0.0;
        if (face_found) {
            for (const AuColumn& column : au_columns) {
                const double scaled = std::clamp(number(column.index) / 5.0, 0.0, 1.0);
                const double rounded = std::round(scaled * 1000.0) / 1000.0;
                if (rounded < kOpenFaceIntensityFloor) continue;
                expression.units.push_back(
                    {column.au, static_cast<float>(rounded), facs::Side::Both});
            }
        } else {
            ++source.neutral_frames;
        }
        SourceFrame frame;
        frame.packet = facs::formatPacket(expression);
        frame.seconds = timestamp - *first_timestamp;
        frame.line = line_number;
        checkPacketSize(frame.packet, at(origin, line_number));
        source.frames.push_back(std::move(frame));
    }
    if (input.bad()) throw SourceError(origin + ": read error: " + std::strerror(errno));
    if (source.frames.empty()) throw SourceError(origin + ": the OpenFace CSV has no frames");
    return source;
}

StreamSource loadSource(const std::filesystem::path& path, const facs::ExpressionSet* names) {
    const std::string origin = path.string();
    std::ifstream file(path, std::ios::binary);
    if (!file) throw SourceError(origin + ": cannot open: " + std::strerror(errno));
    std::string first_line;
    while (std::getline(file, first_line) && trim(first_line).empty()) {
    }
    std::string extension = path.extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    file.clear();
    file.seekg(0);
    if (isOpenFaceHeader(first_line)) return parseOpenFaceCsv(file, origin);
    if (extension == ".csv")
        throw SourceError(origin +
                          ":1: not an OpenFace CSV: its header needs a 'timestamp' column and "
                          "AU intensity columns (AU01_r, AU02_r, ...)");
    std::ostringstream text;
    text << file.rdbuf();
    return parseScript(text.str(), origin, names);
}

StreamSource basicExpressionsSource(const facs::ExpressionSet& names) {
    StreamSource source;
    source.origin = "the six basic expressions";
    source.kind = SourceKind::Script;
    int line = 0;
    for (const char* name : {"surprise", "fear", "disgust", "anger", "happiness", "sadness"}) {
        ++line;
        const facs::NamedExpression* named = names.find(name);
        if (!named)
            throw SourceError(std::string("the expression set has no '") + name +
                              "', one of the six basic expressions");
        source.frames.push_back({facs::formatPacket(named->expression), 0.0, line});
    }
    return source;
}

}  // namespace facsimile::stream
