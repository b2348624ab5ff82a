#include "stream/number_format.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>

namespace facsimile::stream {

std::string shortestNumber(double value) {
    std::array<char, 32> buffer{};
    const auto [end, error] = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
    return error == std::errc() ? std::string(buffer.data(), end) : std::to_string(value);
}

double roundTo(double value, int decimals) {
    const double scale = std::pow(10.0, decimals);
    return std::round(value * scale) / scale;
}

double roundToMilliseconds(double seconds) {
    return roundTo(seconds, 3);
}

std::string formatMilliseconds(double seconds) {
    // Times on the wire are at most 10^9 s: whole milliseconds, written without an exponent.
    constexpr double kMaxWireSeconds = 1e9;
    const long long ms = std::llround(std::clamp(seconds, 0.0, kMaxWireSeconds) * 1000.0);
    std::string text = std::to_string(ms / 1000);
    if (const long long fraction = ms % 1000; fraction != 0) {
        std::string digits = std::to_string(fraction);
        digits.insert(0, 3 - digits.size(), '0');
        while (digits.back() == '0') digits.pop_back();
        text += "." + digits;
    }
    return text;
}

}  // namespace facsimile::stream
