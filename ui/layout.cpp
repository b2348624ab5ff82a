#include "ui/layout.hpp"

#include <algorithm>
#include <cmath>

namespace facsimile::ui {

std::string_view zoneName(Zone zone) {
    switch (zone) {
        case Zone::Left: return "left";
        case Zone::Right: return "right";
        case Zone::Bottom: return "bottom";
        case Zone::Centre: return "centre";
    }
    return "centre";
}

const Rect& ZoneLayout::zone(Zone z) const {
    switch (z) {
        case Zone::Left: return left;
        case Zone::Right: return right;
        case Zone::Bottom: return bottom;
        case Zone::Centre: return centre;
    }
    return centre;
}

ZoneLayout computeLayout(const Rect& work, const LayoutState& state, bool has_left, bool has_right,
                         bool has_bottom) {
    ZoneLayout out;
    float gap = kSplitterThickness;
    float gaps = (has_left ? gap : 0) + (has_right ? gap : 0);
    float available = std::max(0.0f, work.width - kMinimumCentre - gaps);
    float left = 0, right = 0;
    if (has_left) {
        float room = std::max(kMinimumZone, available - (has_right ? kMinimumZone : 0));
        left = std::clamp(state.left_width, kMinimumZone, room);
    }
    if (has_right) right = std::clamp(state.right_width, kMinimumZone, std::max(kMinimumZone, available - left));
    left = std::round(left);
    right = std::round(right);
    float centre_x = work.x + left + (has_left ? gap : 0);
    float centre_right = work.x + work.width - right - (has_right ? gap : 0);
    float centre_width = std::max(0.0f, centre_right - centre_x);
    float bottom = 0;
    if (has_bottom) {
        float room = std::max(kMinimumZone, work.height - kMinimumCentre - gap);
        bottom = std::round(std::clamp(state.bottom_height, kMinimumZone, room));
    }
    float centre_height = std::max(0.0f, work.height - bottom - (has_bottom ? gap : 0));
    if (has_left) {
        out.left = {work.x, work.y, left, work.height};
        out.splitter_left = {work.x + left, work.y, gap, work.height};
    }
    if (has_right) {
        out.right = {work.x + work.width - right, work.y, right, work.height};
        out.splitter_right = {work.x + work.width - right - gap, work.y, gap, work.height};
    }
    out.centre = {centre_x, work.y, centre_width, centre_height};
    if (has_bottom) {
        out.splitter_bottom = {centre_x, work.y + centre_height, centre_width, gap};
        out.bottom = {centre_x, work.y + centre_height + gap, centre_width, bottom};
    }
    return out;
}

}  // namespace facsimile::ui
