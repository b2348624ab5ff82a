#pragma once
// The stream layer's one home for writing numbers and durations in messages and on the wire.

#include <string>

namespace facsimile::stream {

/// The shortest text that reads back as `value`: "0.5", "60", "1e-300".
std::string shortestNumber(double value);

/// `value` rounded to `decimals` decimal places (for reports: 0.123456 -> 0.123 at 3).
double roundTo(double value, int decimals);

/// Seconds rounded to the nearest whole millisecond (the resolution of times on the wire and in
/// reports). Not clamped.
double roundToMilliseconds(double seconds);

/// Seconds rounded to the millisecond, clamped to 0..1e9, in the shortest text: "2.44", "3",
/// "0.005". The form of times on an extension's wire.
std::string formatMilliseconds(double seconds);

}  // namespace facsimile::stream
