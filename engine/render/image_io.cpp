#include "render/image_io.hpp"

#include <cerrno>
#include <cstring>
#include <system_error>

#include <stb_image.h>
#include <stb_image_write.h>
#include <unistd.h>

namespace facsimile::render {

void writePng(const std::filesystem::path& path, const Image& image) {
    if (image.width <= 0 || image.height <= 0 ||
        image.rgba.size() != static_cast<std::size_t>(image.width) * image.height * 4) {
        throw ImageError(path.string() + ": the image to write is empty or the wrong size");
    }
    std::filesystem::path temporary = path;
    temporary += ".tmp-" + std::to_string(::getpid());
    if (!stbi_write_png(temporary.c_str(), image.width, image.height, 4, image.rgba.data(), image.width * 4)) {
        int error = errno;
        std::error_code ignored;
        std::filesystem::remove(temporary, ignored);
        throw ImageError(path.string() + ": cannot write the PNG: " +
                         (error ? std::strerror(error) : "the encoder failed"));
    }
    std::error_code error;
    std::filesystem::rename(temporary, path, error);
    if (error) {
        std::error_code ignored;
        std::filesystem::remove(temporary, ignored);
        throw ImageError(path.string() + ": cannot replace the file: " + error.message());
    }
}

Image readPng(const std::filesystem::path& path) {
    int width = 0, height = 0, channels = 0;
    unsigned char* pixels = stbi_load(path.c_str(), &width, &height, &channels, 4);
    if (!pixels) throw ImageError(path.string() + ": cannot read the image: " + stbi_failure_reason());
    Image image{width, height, std::vector<std::uint8_t>(pixels, pixels + static_cast<std::size_t>(width) * height * 4)};
    stbi_image_free(pixels);
    return image;
}

}  // namespace facsimile::render
