#include "stream/csv_fields.hpp"

#include <charconv>
#include <cmath>
#include <sstream>
#include <system_error>

namespace facsimile::stream {
namespace {
bool isFieldSpace(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}
}  // namespace

std::string_view trimText(std::string_view text) {
    while (!text.empty() && isFieldSpace(text.front())) text.remove_prefix(1);
    while (!text.empty() && isFieldSpace(text.back())) text.remove_suffix(1);
    return text;
}

std::string_view withoutByteOrderMark(std::string_view line) {
    if (line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);
    return line;
}

std::vector<std::string_view> splitCsvFields(std::string_view line) {
    std::vector<std::string_view> fields;
    std::size_t start = 0;
    while (true) {
        const std::size_t comma = line.find(',', start);
        fields.push_back(trimText(line.substr(
            start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
        if (comma == std::string_view::npos) break;
        start = comma + 1;
    }
    return fields;
}

std::optional<double> parseFiniteNumber(std::string_view text) {
    double value = 0;
    auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    if (ec != std::errc() || ptr != text.data() + text.size() || text.empty() ||
        !std::isfinite(value))
        return std::nullopt;
    return value;
}

std::string fixedDecimals(double value, int decimals) {
    std::ostringstream out;
    out.setf(std::ios::fixed);
    out.precision(decimals);
    out << value;
    return out.str();
}

}  // namespace facsimile::stream
