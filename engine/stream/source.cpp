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
#include "stream/csv_fields.hpp"
#include "stream/protocol.hpp"

namespace facsimile::stream {
namespace {

std::string at(const std::string& origin, int line) {
    return origin + ":" + std::to_string(line) + ": ";
}

void checkPacketSize(const std::string& packet, const std::string& where) {
    if (packet.size() > kMaxPacketBytes)
        throw SourceError(where + "the packet would be " + std::to_string(packet.size()) +
                          " bytes, over the protocol's " + std::to_string(kMaxPacketBytes) +
                          "-byte limit");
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
        text += " frames over " + fixedDecimals(duration, 2) + " s (OpenFace CSV";
        if (duration > 0 && frames.size() > 1)
            text +=
                ", " + fixedDecimals(static_cast<double>(frames.size() - 1) / duration, 1) + " fps";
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
        const std::string_view content = trimText(line);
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

StreamSource loadSource(const std::filesystem::path& path, const facs::ExpressionSet* names,
                        const OpenFaceOptions& openface) {
    const std::string origin = path.string();
    std::ifstream file(path, std::ios::binary);
    if (!file) throw SourceError(origin + ": cannot open: " + std::strerror(errno));
    std::string first_line;
    while (std::getline(file, first_line) && trimText(first_line).empty()) {
    }
    std::string extension = path.extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    file.clear();
    file.seekg(0);
    if (isOpenFaceHeader(first_line)) return parseOpenFaceCsv(file, origin, openface);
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
