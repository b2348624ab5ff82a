#pragma once
// One dockable panel of the suite. A panel draws its contents into whatever window or tab the
// shell gives it (it never calls ImGui::Begin itself), so it can live in any zone.

#include <string>

#include "ui/layout.hpp"

namespace facsimile::ui {

struct SuiteState;

class Panel {
public:
    virtual ~Panel() = default;
    /// Stable title, also the ImGui ID and the name in settings files.
    virtual const char* title() const = 0;
    virtual void draw(SuiteState& state) = 0;

    bool visible = true;
    Zone zone = Zone::Left;
    bool floating = false;  ///< drawn in its own movable window instead of its zone
    bool bring_forward = false;  ///< select its tab (or focus its window) on the next frame
};

}  // namespace facsimile::ui
