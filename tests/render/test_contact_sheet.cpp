// Contact sheets lay tiles out in a grid with a label under each.

#include <doctest/doctest.h>

#include "render/contact_sheet.hpp"

using namespace facsimile::render;

TEST_CASE("tiles are placed in a grid and labels are drawn") {
    Image red{10, 8, std::vector<std::uint8_t>(10 * 8 * 4, 0)};
    for (std::size_t i = 0; i < red.rgba.size(); i += 4) {
        red.rgba[i] = 255;
        red.rgba[i + 3] = 255;
    }
    std::vector<LabelledImage> tiles{{"a", red}, {"b", red}, {"c", red}};
    Image sheet = makeContactSheet(tiles, 2);
    CHECK(sheet.width > 2 * 10);
    CHECK(sheet.height > 2 * 8);
    // The first tile's top-left pixel is red, and somewhere a label pixel is light grey.
    const auto* first = &sheet.rgba[(6 * static_cast<std::size_t>(sheet.width) + 6) * 4];
    CHECK(first[0] == 255);
    CHECK(first[1] == 0);
    bool label = false;
    for (std::size_t i = 0; i < sheet.rgba.size(); i += 4) label |= sheet.rgba[i] == 230 && sheet.rgba[i + 1] == 230;
    CHECK(label);
    CHECK_THROWS_AS(makeContactSheet({}, 3), ImageError);
}
