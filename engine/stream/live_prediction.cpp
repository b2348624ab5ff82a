#include "stream/live_prediction.hpp"

#include <algorithm>
#include <cmath>

namespace facsimile::stream {
namespace {

bool unitLess(int au_a, facs::Side side_a, int au_b, facs::Side side_b) {
    return au_a != au_b ? au_a < au_b : static_cast<int>(side_a) < static_cast<int>(side_b);
}

}  // namespace

double LivePredictor::Unit::slope() const {
    if (!previous_seconds || !(last_seconds > *previous_seconds)) return 0.0;
    return (static_cast<double>(last) - previous) / (last_seconds - *previous_seconds);
}

float LivePredictor::Unit::valueAt(double seconds) const {
    if (!linear) return last;
    const double ahead = std::clamp(seconds - last_seconds, 0.0, kHorizonSeconds);
    return static_cast<float>(std::clamp(static_cast<double>(last) + slope() * ahead, 0.0, 1.0));
}

void LivePredictor::receive(double seconds, const std::vector<facs::AuActivation>& samples) {
    for (const facs::AuActivation& sample : samples) {
        // A both-sides sample replaces its sided units and a sided one the both-sides unit.
        std::erase_if(units_, [&](const Unit& unit) {
            return unit.au == sample.au && unit.side != sample.side &&
                   (unit.side == facs::Side::Both || sample.side == facs::Side::Both);
        });
        auto it = std::find_if(units_.begin(), units_.end(), [&](const Unit& unit) {
            return unit.au == sample.au && unit.side == sample.side;
        });
        if (it == units_.end()) {
            Unit unit;
            unit.au = sample.au;
            unit.side = sample.side;
            unit.last_seconds = seconds;
            unit.last = sample.intensity;
            units_.insert(std::upper_bound(units_.begin(), units_.end(), unit,
                                           [](const Unit& a, const Unit& b) {
                                               return unitLess(a.au, a.side, b.au, b.side);
                                           }),
                          unit);
            continue;
        }
        Unit& unit = *it;
        // Would the line through the last two samples have come closer to this one than
        // holding the last? Decided from what both sides hold, so nothing on the wire says it.
        Unit as_line = unit;
        as_line.linear = true;
        const double hold_error = std::abs(static_cast<double>(sample.intensity) - unit.last);
        const double line_error =
            std::abs(static_cast<double>(sample.intensity) - as_line.valueAt(seconds));
        unit.linear = unit.previous_seconds.has_value() && line_error < hold_error;
        unit.previous_seconds = unit.last_seconds;
        unit.previous = unit.last;
        unit.last_seconds = seconds;
        unit.last = sample.intensity;
    }
}

const LivePredictor::Unit* LivePredictor::find(int au, facs::Side side) const {
    for (const Unit& unit : units_)
        if (unit.au == au && unit.side == side) return &unit;
    return nullptr;
}

float LivePredictor::valueAt(int au, facs::Side side, double seconds) const {
    const Unit* unit = find(au, side);
    return unit ? unit->valueAt(seconds) : 0.0f;
}

std::vector<facs::AuActivation> LivePredictor::at(double seconds) const {
    std::vector<facs::AuActivation> aus;
    for (const Unit& unit : units_)
        if (const float value = unit.valueAt(seconds); value > 0.0f)
            aus.push_back({unit.au, value, unit.side});
    return aus;
}

bool LivePredictor::moving(double seconds) const {
    return std::any_of(units_.begin(), units_.end(), [&](const Unit& unit) {
        return unit.linear && unit.slope() != 0.0 && seconds < unit.last_seconds + kHorizonSeconds;
    });
}

}  // namespace facsimile::stream
