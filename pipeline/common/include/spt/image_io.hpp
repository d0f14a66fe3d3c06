// Image input and output through OpenImageIO, and the colour model of the trees.
//
// Reading turns any image OIIO can read into planes of 8- or 16-bit levels:
//  - 8-bit files stay 8-bit, 16-bit files stay 16-bit;
//  - any other sample type (float, half, 32-bit) is quantized to 16 bits:
//    q = round((v - lo) / (hi - lo) * 65535) with lo = min(0, min v), hi = max(1, max v),
//    lo/hi recorded so that float output (EXR) maps back;
//  - 1 channel -> "gray"; 3 -> RGB converted to full-range YCbCr (JPEG formulas, chroma
//    centred at half range) -> "ycbcr"; an alpha channel is kept as its own plane "A";
//    palette images arrive expanded by OIIO; CMYK and more than 4 channels are refused.
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "spt/document.hpp"
#include "spt/image_write_options.hpp"
#include "spt/staged_file.hpp"

namespace spt {

struct PlaneImage {
    std::uint32_t width = 0, height = 0;
    std::uint8_t bit_depth = 8;           // 8 or 16
    std::string color_model = "gray";     // gray, gray+alpha, ycbcr, ycbcr+alpha
    std::vector<std::string> names;       // per plane: gray | Y Cb Cr | A
    std::vector<std::vector<std::uint16_t>> planes;  // width*height levels each
    double float_lo = 0.0, float_hi = 1.0;           // quantization range of float inputs
    bool from_float = false;
    std::string source_format;            // OIIO format name
    int orientation = 1;                  // EXIF/TIFF display orientation 1..8 (1 = upright)
};

struct ImageReadOptions {
    std::uint64_t max_pixels = kMaxImagePixels;  // width*height above this is refused before reading
    bool to_gray = false;                   // keep only luma (Y) of a colour image
};

// Throws spt::Error: 66 missing file, 65 unreadable / malformed / refused image.
PlaneImage read_image(const std::string& path, const ImageReadOptions& options);

// While an image is decoded, fd 2 points at /dev/null (codec libraries print their own lines
// beside OpenImageIO's error). Reads hold this lock for that time, one at a time; a thread that
// writes to stderr while others may read images holds it too, or its lines are lost.
std::mutex& stderr_mutex();

// Planes (gray | Y Cb Cr, optional alpha) back to interleaved gray/RGB(A) samples at the
// same bit depth. Only the planes plane_is_written names are read (the others may be empty).
std::vector<std::uint16_t> planes_to_interleaved(const PlaneImage& image, int* channels_out);
// Whether planes_to_interleaved reads plane i of planes named `names`: Y Cb Cr (or the gray
// plane) and a last plane named A. A container may hold up to 255 channels; an image file
// gets at most four, so the others need no rendering.
bool plane_is_written(const std::vector<std::string>& names, std::size_t i);

// Writes interleaved samples. The format follows the extension (png, tif/tiff, pgm/ppm/pnm,
// exr, ...); bit_depth 8/16 for integer formats; `how` as ImageWriteOptions says. Atomic
// (temp + rename).
void write_image(const std::string& path, std::uint32_t width, std::uint32_t height, int channels,
                 std::uint8_t bit_depth, const std::vector<std::uint16_t>& samples, const ImageWriteOptions& how = {});
// The same, left under a temporary name beside `path` (errors name `path`) for commit_staged.
StagedFile stage_image(const std::string& path, std::uint32_t width, std::uint32_t height, int channels,
                       std::uint8_t bit_depth, const std::vector<std::uint16_t>& samples,
                       const ImageWriteOptions& how = {});

// The colour transforms (exposed for tests): full-range JPEG YCbCr at `max_value` (255 or 65535).
void rgb_to_ycbcr(int r, int g, int b, int max_value, std::uint16_t& y, std::uint16_t& cb, std::uint16_t& cr);
void ycbcr_to_rgb(int y, int cb, int cr, int max_value, std::uint16_t& r, std::uint16_t& g, std::uint16_t& b);

// XXH64 of a file's bytes as 16 hex digits (provenance in META).
std::string file_content_hash(const std::string& path);

}  // namespace spt
