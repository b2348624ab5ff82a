#pragma once
// Contact sheets: labelled tiles of rendered images in a grid, for stimulus sets and docs.
// Pure image work, no OpenGL.

#include <string>
#include <utility>
#include <vector>

#include "render/image_io.hpp"

namespace facsimile::render {

struct LabelledImage {
    std::string label;
    Image image;
};

/// Lays the tiles out `columns` wide (all tiles take the size of the first), each with its
/// label underneath. Throws ImageError when there are no tiles.
Image makeContactSheet(const std::vector<LabelledImage>& tiles, int columns);

/// Draws `text` into `image` with its top-left corner at (x, y), `scale` pixels per font unit.
void drawText(Image& image, int x, int y, const std::string& text, int scale, std::uint8_t grey);

}  // namespace facsimile::render
