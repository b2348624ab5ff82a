#pragma once
// Small text helpers shared by the source readers (scripts, OpenFace CSV): trimming, splitting a
// CSV line into fields, and strict number parsing. Pure functions; any thread.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace facsimile::stream {

/// Without leading and trailing spaces, tabs and line ends.
std::string_view trimText(std::string_view text);
/// Without a UTF-8 byte-order mark at the start.
std::string_view withoutByteOrderMark(std::string_view line);
/// The comma-separated fields of a line, each trimmed (OpenFace writes ", " in some releases).
std::vector<std::string_view> splitCsvFields(std::string_view line);
/// The whole text as a finite number, or nullopt ("", "nan", "1.5x", "inf").
std::optional<double> parseFiniteNumber(std::string_view text);
/// `value` with `decimals` digits after the point, for messages.
std::string fixedDecimals(double value, int decimals);

}  // namespace facsimile::stream
