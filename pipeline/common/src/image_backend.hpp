// Internal: the OpenImageIO side of image I/O, built as a module (libspt_image_oiio.so) that
// the tools load on their first image read or write. Debian's OpenImageIO pulls in ~260 shared
// libraries and costs ~0.3 s of start-up per process; loading it only when an image is touched
// keeps tools that write no image (an edit step in a make pipeline, locate) fast.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "spt/image_write_options.hpp"

namespace spt {

// Decoded samples as the file holds them: interleaved, 8- or 16-bit (float files already
// quantized by the documented rule, with their range).
struct RawImage {
    std::uint32_t width = 0, height = 0;
    int channels = 0;
    int alpha_channel = -1;   // index, or -1 without alpha
    std::uint8_t bit_depth = 8;
    bool from_float = false;
    double float_lo = 0.0, float_hi = 1.0;
    std::string format_name;  // OIIO's
    int orientation = 1;      // EXIF/TIFF orientation 1..8 (pixels are as stored; 1 = upright)
    std::vector<std::uint16_t> samples;
};

inline constexpr int kImageBackendAbi = 4;

// Both functions throw spt::Error with the messages and exit codes of image_io.hpp.
struct ImageBackend {
    int abi;
    // Refuses what read_image refuses (geometry, more than max_pixels before any large
    // allocation, channel count, CMYK), then decodes.
    void (*read)(const std::string& path, std::uint64_t max_pixels, RawImage& out);
    // Writes `samples` to `file` (the writer chosen by its extension) as `how` says; `shown` is
    // the path named in errors.
    void (*write)(const std::string& file, const std::string& shown, std::uint32_t width, std::uint32_t height,
                  int channels, std::uint8_t bit_depth, const std::vector<std::uint16_t>& samples,
                  const ImageWriteOptions& how);
};

}  // namespace spt

// The module's one entry point.
extern "C" const spt::ImageBackend* spt_image_backend();
