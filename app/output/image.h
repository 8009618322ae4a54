// An RGB picture in memory (previews, contact-sheet tiles, checkpoints of them).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace swirl {

struct Image {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgb;  // row-major from the top row, 3 bytes per pixel, sRGB
    std::uint8_t* pixel(int x, int y) { return rgb.data() + 3 * (std::size_t(y) * width + x); }
    const std::uint8_t* pixel(int x, int y) const { return rgb.data() + 3 * (std::size_t(y) * width + x); }
};

// Box-filtered reduction to `width` pixels (height keeps the aspect).
Image downscale(const Image& in, int width);
// Images (all the same size) tiled left to right, top to bottom, `columns` per row, on a dark background.
Image contactSheet(const std::vector<Image>& tiles, int columns);

// PNG bytes (8-bit RGB) via libpng; throws std::runtime_error on failure.
std::string encodePng(const Image& image);

}  // namespace swirl
