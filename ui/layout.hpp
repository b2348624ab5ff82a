#pragma once
// Dock zones around the face viewport, laid out by a pure function of the window's work area
// and the layout state (no ImGui here, so it is unit-tested on its own). Dear ImGui 1.86 has
// no docking branch, so the suite pins one window per zone and puts the zone's panels in tabs.

#include <array>
#include <string_view>

namespace facsimile::ui {

enum class Zone { Left, Right, Bottom, Centre };
inline constexpr std::array<Zone, 4> kAllZones{Zone::Left, Zone::Right, Zone::Bottom, Zone::Centre};

std::string_view zoneName(Zone zone);

struct Rect {
    float x = 0, y = 0, width = 0, height = 0;
    bool empty() const { return width <= 0 || height <= 0; }
    friend bool operator==(const Rect&, const Rect&) = default;
};

/// Sizes the user sets with the splitters, in pixels. Zones without a visible panel collapse.
struct LayoutState {
    float left_width = 380;
    float right_width = 400;
    float bottom_height = 300;
    friend bool operator==(const LayoutState&, const LayoutState&) = default;
};

struct ZoneLayout {
    Rect left, right, bottom, centre;
    Rect splitter_left, splitter_right, splitter_bottom;  ///< the draggable gaps; empty when unused
    const Rect& zone(Zone z) const;
};

inline constexpr float kSplitterThickness = 6.0f;
inline constexpr float kMinimumZone = 120.0f;
inline constexpr float kMinimumCentre = 200.0f;

/// Left and right zones span the full height; the bottom zone sits under the viewport only.
/// Sizes are clamped so the centre keeps at least kMinimumCentre and every zone kMinimumZone,
/// and rounded to whole pixels.
ZoneLayout computeLayout(const Rect& work, const LayoutState& state, bool has_left, bool has_right,
                         bool has_bottom);

}  // namespace facsimile::ui
