#include "render/contact_sheet.hpp"

#include <algorithm>
#include <vector>

// stb_easy_font is a single header of static functions, some of which we do not use.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#include <stb_easy_font.h>
#pragma GCC diagnostic pop

namespace facsimile::render {

void drawText(Image& image, int x, int y, const std::string& text, int scale, std::uint8_t grey) {
    // stb_easy_font emits axis-aligned quads of 4 vertices, 16 bytes each (x, y, z, rgba).
    std::vector<char> buffer(text.size() * 270 + 64);
    std::string copy = text;
    unsigned char colour[4] = {grey, grey, grey, 255};
    int quads = stb_easy_font_print(0, 0, copy.data(), colour, buffer.data(), static_cast<int>(buffer.size()));
    const auto* vertices = reinterpret_cast<const float*>(buffer.data());
    for (int q = 0; q < quads; ++q) {
        const float* v = vertices + q * 16;  // 4 vertices x 4 floats
        int x0 = x + static_cast<int>(v[0] * scale), y0 = y + static_cast<int>(v[1] * scale);
        int x1 = x + static_cast<int>(v[8] * scale), y1 = y + static_cast<int>(v[9] * scale);
        for (int py = std::max(0, y0); py < std::min(image.height, y1); ++py) {
            for (int px = std::max(0, x0); px < std::min(image.width, x1); ++px) {
                auto* p = &image.rgba[(static_cast<std::size_t>(py) * image.width + px) * 4];
                p[0] = p[1] = p[2] = grey;
                p[3] = 255;
            }
        }
    }
}

Image makeContactSheet(const std::vector<LabelledImage>& tiles, int columns) {
    if (tiles.empty()) throw ImageError("contact sheet: there are no images to lay out");
    columns = std::clamp(columns, 1, static_cast<int>(tiles.size()));
    int rows = (static_cast<int>(tiles.size()) + columns - 1) / columns;
    const int tile_w = tiles.front().image.width, tile_h = tiles.front().image.height;
    const int scale = std::max(2, tile_w / 160);
    const int label_h = 12 * scale;
    const int gap = 6;
    Image sheet;
    sheet.width = columns * (tile_w + gap) + gap;
    sheet.height = rows * (tile_h + label_h + gap) + gap;
    sheet.rgba.assign(static_cast<std::size_t>(sheet.width) * sheet.height * 4, 24);
    for (std::size_t i = 3; i < sheet.rgba.size(); i += 4) sheet.rgba[i] = 255;
    for (std::size_t t = 0; t < tiles.size(); ++t) {
        int col = static_cast<int>(t) % columns, row = static_cast<int>(t) / columns;
        int ox = gap + col * (tile_w + gap), oy = gap + row * (tile_h + label_h + gap);
        const Image& image = tiles[t].image;
        for (int y = 0; y < std::min(tile_h, image.height); ++y) {
            for (int x = 0; x < std::min(tile_w, image.width); ++x) {
                const auto* src = &image.rgba[(static_cast<std::size_t>(y) * image.width + x) * 4];
                auto* dst = &sheet.rgba[(static_cast<std::size_t>(oy + y) * sheet.width + ox + x) * 4];
                std::copy_n(src, 4, dst);
            }
        }
        drawText(sheet, ox + 4, oy + tile_h + scale * 2, tiles[t].label, scale, 230);
    }
    return sheet;
}

}  // namespace facsimile::render
