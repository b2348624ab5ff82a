// The dock-zone layout is a pure function of the work area and the splitter sizes.

#include <doctest/doctest.h>

#include "ui/layout.hpp"

using namespace facsimile::ui;

TEST_CASE("zones tile the work area around the viewport") {
    Rect work{0, 20, 1600, 960};
    ZoneLayout l = computeLayout(work, LayoutState{}, true, true, true);
    CHECK(l.left == Rect{0, 20, 380, 960});
    CHECK(l.right == Rect{1600 - 400, 20, 400, 960});
    CHECK(l.centre.x == 380 + kSplitterThickness);
    CHECK(l.centre.x + l.centre.width + kSplitterThickness == l.right.x);
    CHECK(l.bottom.height == 300);
    CHECK(l.bottom.y + l.bottom.height == work.y + work.height);
    CHECK(l.centre.height + kSplitterThickness + l.bottom.height == work.height);
    CHECK(l.bottom.x == l.centre.x);
    CHECK(l.bottom.width == l.centre.width);
}

TEST_CASE("zones without panels collapse and give their room to the viewport") {
    Rect work{0, 0, 1000, 700};
    ZoneLayout l = computeLayout(work, LayoutState{}, true, false, false);
    CHECK(l.right.empty());
    CHECK(l.bottom.empty());
    CHECK(l.splitter_right.empty());
    CHECK(l.centre.x + l.centre.width == 1000);
    CHECK(l.centre.height == 700);
}

TEST_CASE("splitter sizes are clamped so the viewport and every zone stay usable") {
    Rect work{0, 0, 900, 600};
    LayoutState huge{5000, 5000, 5000};
    ZoneLayout l = computeLayout(work, huge, true, true, true);
    CHECK(l.centre.width >= kMinimumCentre - 1);
    CHECK(l.right.width >= kMinimumZone);
    CHECK(l.centre.height >= kMinimumCentre - 1);
    LayoutState tiny{1, 1, 1};
    ZoneLayout t = computeLayout(work, tiny, true, true, true);
    CHECK(t.left.width == kMinimumZone);
    CHECK(t.right.width == kMinimumZone);
    CHECK(t.bottom.height == kMinimumZone);
}

TEST_CASE("sizes are whole pixels") {
    ZoneLayout l = computeLayout(Rect{0, 0, 1333, 777}, LayoutState{300.4f, 299.6f, 200.5f}, true, true, true);
    CHECK(l.left.width == 300);
    CHECK(l.right.width == 300);
    CHECK(l.bottom.height == 201);
}
