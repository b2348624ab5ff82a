#include "stream/extension.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <system_error>

namespace facsimile::stream {
namespace {

/// Longest time an extension packet may carry, in seconds (about 31 years): keeps the
/// millisecond arithmetic exact in a double.
constexpr double kMaxSeconds = 1e9;

/// "2.44" -> 2.44: digits with at most one '.', nothing else. Throws NotationError at `offset`.
double parseSeconds(std::string_view text, std::size_t offset) {
    bool dot = false;
    bool digit = false;
    for (char c : text) {
        if (c == '.' && !dot) {
            dot = true;
        } else if (c >= '0' && c <= '9') {
            digit = true;
        } else {
            throw facs::NotationError(
                offset, "time '" + std::string(text) + "' is not a number of seconds (e.g. 2.44)");
        }
    }
    double value = 0;
    const auto [ptr, ec] =
        std::from_chars(text.data(), text.data() + text.size(), value, std::chars_format::fixed);
    if (!digit || ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(value) ||
        value > kMaxSeconds)
        throw facs::NotationError(
            offset, "time '" + std::string(text) + "' is not a number of seconds (e.g. 2.44)");
    return value;
}

std::vector<std::string_view> splitCommas(std::string_view text) {
    std::vector<std::string_view> parts;
    std::size_t start = 0;
    while (true) {
        const std::size_t comma = text.find(',', start);
        parts.push_back(
            text.substr(start, comma == std::string_view::npos ? comma : comma - start));
        if (comma == std::string_view::npos) return parts;
        start = comma + 1;
    }
}

}  // namespace

std::string_view streamModeName(StreamMode mode) {
    switch (mode) {
        case StreamMode::Full:
            return "full";
        case StreamMode::Changes:
            return "changes";
        case StreamMode::Keyframes:
            return "keyframes";
        case StreamMode::Live:
            return "live";
    }
    return "full";
}

std::optional<StreamMode> parseStreamMode(std::string_view text) {
    for (StreamMode mode :
         {StreamMode::Full, StreamMode::Changes, StreamMode::Keyframes, StreamMode::Live})
        if (text == streamModeName(mode)) return mode;
    return std::nullopt;
}

bool isExtensionBody(std::string_view body) {
    return !body.empty() && (body.front() == '?' || body.front() == '=' || body.front() == '@');
}

ExtensionPacket parseExtensionBody(std::string_view body) {
    ExtensionPacket packet;
    if (!isExtensionBody(body)) throw facs::NotationError(0, "not an extension packet");
    const char kind = body.front();
    const std::string_view rest = body.substr(1);
    if (kind == '?') {
        packet.type = ExtensionPacket::Type::Hello;
        if (rest.empty()) return packet;
        std::size_t offset = 1;
        for (std::string_view name : splitCommas(rest)) {
            if (name.empty()) throw facs::NotationError(offset, "empty mode name in a hello");
            if (const std::optional<StreamMode> mode = parseStreamMode(name)) {
                if (std::find(packet.modes.begin(), packet.modes.end(), *mode) ==
                    packet.modes.end())
                    packet.modes.push_back(*mode);
            } else {
                packet.unknown.emplace_back(name);
            }
            offset += name.size() + 1;
        }
        return packet;
    }
    if (kind == '=') {
        packet.type = ExtensionPacket::Type::Accept;
        const std::size_t at = rest.find('@');
        const std::string_view name = rest.substr(0, at);
        const std::optional<StreamMode> mode = parseStreamMode(name);
        if (!mode)
            throw facs::NotationError(1, "unknown stream mode '" + std::string(name) +
                                             "' (full, changes, keyframes or live)");
        packet.mode = *mode;
        if (at != std::string_view::npos)
            packet.seconds = parseSeconds(rest.substr(at + 1), at + 2);
        return packet;
    }
    packet.type = ExtensionPacket::Type::Timed;
    const std::size_t comma = rest.find(',');
    packet.seconds = parseSeconds(rest.substr(0, comma), 1);
    if (comma == std::string_view::npos) return packet;
    const std::string_view tokens = rest.substr(comma + 1);
    try {
        if (tokens.empty()) throw facs::NotationError(0, "empty token");
        packet.aus = facs::parseExpression(tokens).units;
    } catch (const facs::NotationError& error) {
        throw facs::NotationError(error.position() + comma + 2, error.reason());
    }
    return packet;
}

std::string helloPacket(const std::vector<StreamMode>& modes) {
    std::string text = "{?";
    for (std::size_t i = 0; i < modes.size(); ++i) {
        if (i) text += ',';
        text += streamModeName(modes[i]);
    }
    return text + "}";
}

std::string acceptPacket(StreamMode mode, std::optional<double> base_seconds) {
    std::string text = "{=" + std::string(streamModeName(mode));
    if (base_seconds) text += "@" + formatMilliseconds(*base_seconds);
    return text + "}";
}

std::string timedPacket(double seconds, const std::vector<facs::AuActivation>& aus) {
    std::string text = "{@" + formatMilliseconds(seconds);
    for (const facs::AuActivation& unit : aus) {
        text += ',';  // not "," + token: a false -Wstringop-overflow from GCC 12 at -O3
        text += hundredthsToken(unit.au, unit.side, toHundredths(unit.intensity));
    }
    return text + "}";
}

int toHundredths(double intensity) {
    return static_cast<int>(std::lround(std::clamp(intensity, 0.0, 1.0) * 100.0));
}

std::string hundredthsToken(int au, facs::Side side, int hundredths) {
    std::string token;
    if (side == facs::Side::Left) token += 'L';
    if (side == facs::Side::Right) token += 'R';
    token += std::to_string(au);
    hundredths = std::clamp(hundredths, 0, 100);
    if (hundredths == 100) return token;
    if (hundredths == 0) return token + ":0";
    if (hundredths % 20 == 0) return token + static_cast<char>('A' + hundredths / 20 - 1);
    token += ":.";
    token += static_cast<char>('0' + hundredths / 10);
    if (hundredths % 10 != 0) token += static_cast<char>('0' + hundredths % 10);
    return token;
}

}  // namespace facsimile::stream
