// An RGB picture in memory (previews, contact-sheet tiles, checkpoints of them).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace swirl {

struct Image {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgb;  // row-major from the top row, 3 bytes per pixel, sRGB
    std::uint8_t* pixel(int x, int y) { return rgb.data() + 3 * (std::size_t(y) * width + x); }
    const std::uint8_t* pixel(int x, int y) const { return rgb.data() + 3 * (std::size_t(y) * width + x); }
};

}  // namespace swirl
