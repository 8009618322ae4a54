#include "app/output/image.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace swirl {

Image downscale(const Image& in, int width) {
    width = std::max(1, std::min(width, in.width));
    const int height = std::max(1, int(std::lround(double(in.height) * width / in.width)));
    Image out;
    out.width = width;
    out.height = height;
    out.rgb.assign(std::size_t(width) * height * 3, 0);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const int x0 = x * in.width / width, x1 = std::max(x0 + 1, (x + 1) * in.width / width);
            const int y0 = y * in.height / height, y1 = std::max(y0 + 1, (y + 1) * in.height / height);
            for (int k = 0; k < 3; ++k) {
                unsigned sum = 0;
                for (int yy = y0; yy < y1; ++yy)
                    for (int xx = x0; xx < x1; ++xx) sum += in.pixel(xx, yy)[k];
                out.pixel(x, y)[k] = std::uint8_t(sum / unsigned((x1 - x0) * (y1 - y0)));
            }
        }
    return out;
}

Image contactSheet(const std::vector<Image>& tiles, int columns) {
    Image sheet;
    if (tiles.empty()) return sheet;
    const int gap = 4, w = tiles[0].width, h = tiles[0].height;
    columns = std::max(1, std::min<int>(columns, int(tiles.size())));
    const int rows = (int(tiles.size()) + columns - 1) / columns;
    sheet.width = columns * w + (columns + 1) * gap;
    sheet.height = rows * h + (rows + 1) * gap;
    sheet.rgb.assign(std::size_t(sheet.width) * sheet.height * 3, 24);
    for (std::size_t t = 0; t < tiles.size(); ++t) {
        const int ox = gap + int(t % columns) * (w + gap), oy = gap + int(t / columns) * (h + gap);
        for (int y = 0; y < std::min(h, tiles[t].height); ++y)
            std::copy_n(tiles[t].pixel(0, y), 3 * std::min(w, tiles[t].width), sheet.pixel(ox, oy + y));
    }
    return sheet;
}

std::string encodePng(const Image& image) {
    if (image.width <= 0 || image.height <= 0) throw std::runtime_error("cannot encode an empty image as PNG");
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    if (!png) throw std::runtime_error("libpng: cannot create a write struct");
    png_infop info = png_create_info_struct(png);
    std::string bytes;
    if (!info || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, info ? &info : nullptr);
        throw std::runtime_error("libpng failed to encode a preview image");
    }
    png_set_write_fn(
        png, &bytes,
        [](png_structp p, png_bytep data, png_size_t n) {
            static_cast<std::string*>(png_get_io_ptr(p))->append(reinterpret_cast<const char*>(data), n);
        },
        nullptr);
    png_set_IHDR(png, info, png_uint_32(image.width), png_uint_32(image.height), 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < image.height; ++y) png_write_row(png, const_cast<png_bytep>(image.pixel(0, y)));
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    return bytes;
}

}  // namespace swirl
