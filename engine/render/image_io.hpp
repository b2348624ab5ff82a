#pragma once
// PNG files: written atomically (temporary file, then rename), so a failed write leaves any
// existing file as it was.

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <vector>

namespace facsimile::render {

class ImageError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

struct Image {
    int width = 0;
    int height = 0;
    std::vector<std::uint8_t> rgba;  ///< rows top first, 4 bytes a pixel
};

/// Throws ImageError naming the file and the reason.
void writePng(const std::filesystem::path& path, const Image& image);
/// Throws ImageError naming the file and the reason.
Image readPng(const std::filesystem::path& path);

}  // namespace facsimile::render
