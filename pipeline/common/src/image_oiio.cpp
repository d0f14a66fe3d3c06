// The OpenImageIO module behind image_io.cpp (see image_backend.hpp).
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <limits>
#include <string_view>
#include <type_traits>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include "image_backend.hpp"
#include "spt/errors.hpp"
#include "spt/oiio_read_name.hpp"
#include "spt/staged_file.hpp"

namespace spt {
namespace {

// "YYYY:MM:DD HH:MM:SS" (the TIFF and EXIF form) of SOURCE_DATE_EPOCH, or of 0.
std::string reproducible_date_time() {
    std::time_t when = 0;
    if (const char* env = std::getenv("SOURCE_DATE_EPOCH")) {
        char* end = nullptr;
        const long long v = std::strtoll(env, &end, 10);
        if (end != env && *end == '\0' && v >= 0 && v < 253402300800LL) when = std::time_t(v);
    }
    std::tm utc{};
    gmtime_r(&when, &utc);
    char text[32];
    std::strftime(text, sizeof text, "%Y:%m:%d %H:%M:%S", &utc);
    return text;
}

std::string one_line(std::string text) {
    std::replace(text.begin(), text.end(), '\n', ' ');
    while (!text.empty() && text.back() == ' ') text.pop_back();
    return text.empty() ? "unknown error" : text;
}

// Some codec libraries under OIIO (libpng) print their own messages on stderr before OIIO
// reports the same error; the tools promise one line per error, so fd 2 points at /dev/null
// while a file is decoded (OIIO's error text is still returned).
class QuietStderr {
public:
    QuietStderr() : saved_(::dup(2)) {
        const int null = ::open("/dev/null", O_WRONLY);
        if (saved_ >= 0 && null >= 0) ::dup2(null, 2);
        if (null >= 0) ::close(null);
    }
    ~QuietStderr() {
        if (saved_ >= 0) {
            ::dup2(saved_, 2);
            ::close(saved_);
        }
    }
    QuietStderr(const QuietStderr&) = delete;
    QuietStderr& operator=(const QuietStderr&) = delete;

private:
    int saved_;
};

// OIIO's reason for a failed read, or what an empty one means: the data ended too soon.
std::string pixel_error(OIIO::ImageInput& input) {
    const std::string text = input.geterror();
    return text.empty() ? "the pixel data is truncated or corrupt" : one_line(text);
}

// All pixels as `type` into `out`. Files are read a strip (scanline files) or a row of tiles
// (tiled files) at a time, the buffer growing only as rows arrive: a 100-byte file whose header
// claims 16000x16000 pixels fails on its first strip instead of allocating gigabytes first.
template <class T>
void read_pixels(OIIO::ImageInput& input, const std::string& path, OIIO::TypeDesc type, std::vector<T>& out) {
    const OIIO::ImageSpec& spec = input.spec();
    const std::size_t row = std::size_t(spec.width) * std::size_t(spec.nchannels);
    bool ok = true;
    if (spec.tile_width > 0) {
        const int strip = std::max(1, spec.tile_height);
        out.clear();
        for (int y = 0; ok && y < spec.height; y += strip) {
            const int rows = std::min(strip, spec.height - y);
            out.resize(row * std::size_t(y + rows));
            ok = input.read_tiles(0, 0, spec.x, spec.x + spec.width, spec.y + y, spec.y + y + rows, spec.z, spec.z + 1, 0,
                                  spec.nchannels, type, out.data() + row * std::size_t(y));
        }
    } else {
        const int strip = static_cast<int>(std::max<std::size_t>(1, (std::size_t(1) << 22) / row));
        out.clear();
        for (int y = 0; ok && y < spec.height; y += strip) {
            const int rows = std::min(strip, spec.height - y);
            out.resize(row * std::size_t(y + rows));
            ok = input.read_scanlines(0, 0, spec.y + y, spec.y + y + rows, 0, 0, spec.nchannels, type,
                                      out.data() + row * std::size_t(y));
        }
    }
    if (!ok) fail(kExitData, path + ": cannot read pixels: " + pixel_error(input));
}

// Premultiplied colour to straight: c / a, rounded half up and clamped for integers. Where a
// float alpha is below 1/255 the colour stays as stored: dividing the faint colour of a nearly
// transparent pixel blows it up (0.01 at alpha 1e-4 is 100) and would stretch the quantization
// range of the whole image for a pixel nobody sees.
template <class T>
void unpremultiply(std::vector<T>& values, int channels, int alpha) {
    for (std::size_t p = 0; p + std::size_t(channels) <= values.size(); p += std::size_t(channels)) {
        const T a = values[p + std::size_t(alpha)];
        for (int c = 0; c < channels; ++c) {
            if (c == alpha) continue;
            T& v = values[p + std::size_t(c)];
            if constexpr (std::is_floating_point_v<T>) {
                if (a >= T(1) / 255) v /= a;
            } else if (a > 0) {
                constexpr std::uint32_t opaque = std::numeric_limits<T>::max();
                v = T(std::min<std::uint64_t>(opaque, (std::uint64_t(v) * opaque + a / 2) / a));
            }
        }
    }
}

// The maxval of a P2, P3, P5 or P6 Netpbm header, capped at 2^20; -1 for other files; 0 (refused
// like maxval 0) for a header this cannot read: a signed number, or no maxval in the first 64 KB.
// OpenImageIO scales samples by maxval without checking it, so maxval 0 turned any file white.
long pnm_maxval(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return -1;
    std::vector<char> head(std::size_t(1) << 16);
    std::size_t got = 0;
    for (ssize_t n; got < head.size() && (n = ::read(fd, head.data() + got, head.size() - got)) > 0;) got += std::size_t(n);
    ::close(fd);
    if (got < 2 || head[0] != 'P' || std::string_view("2356").find(head[1]) == std::string_view::npos) return -1;
    long fields[3];
    std::size_t at = 2;
    for (long& field : fields) {
        for (;;) {  // white space and comments up to the next number
            while (at < got && std::isspace(static_cast<unsigned char>(head[at]))) ++at;
            if (at < got && head[at] == '#') {
                while (at < got && head[at] != '\n') ++at;
                continue;
            }
            break;
        }
        if (at >= got || !std::isdigit(static_cast<unsigned char>(head[at]))) return 0;
        field = 0;
        for (; at < got && std::isdigit(static_cast<unsigned char>(head[at])); ++at)
            field = std::min(field * 10 + (head[at] - '0'), 1L << 20);
    }
    return fields[2];
}

void read_raw(const std::string& path, std::uint64_t max_pixels, RawImage& image) {
    // Keep alpha unassociated, as stored: OIIO would otherwise premultiply colour by alpha.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    const QuietStderr quiet;
    const OiioReadName name(path);
    auto input = OIIO::ImageInput::open(name.name(), &config);
    if (!input) fail(kExitData, path + ": not a readable image: " + one_line(OIIO::geterror()));
    const OIIO::ImageSpec& spec = input->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.depth != 1)
        fail(kExitData, path + ": unsupported image geometry");
    if (spec.deep) fail(kExitData, path + ": deep images are not supported");
    const std::uint64_t pixels = std::uint64_t(spec.width) * std::uint64_t(spec.height);
    if (pixels > max_pixels)
        fail(kExitData, path + ": " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                            " pixels exceeds --max-pixels " + std::to_string(max_pixels));
    // The tree builder indexes the image with a one-pixel border in 28 bits: refused here, before
    // any pixel is decoded, rather than after.
    if ((std::uint64_t(spec.width) + 2) * (std::uint64_t(spec.height) + 2) >= (std::uint64_t(1) << 28))
        fail(kExitData, path + ": " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                            " pixels is too large for the tree builder ((width + 2) x (height + 2) must be below 2^28)");
    const int nch = spec.nchannels;
    if (nch < 1 || nch > 4) fail(kExitData, path + ": " + std::to_string(nch) + " channels (supported: 1 to 4)");
    std::string names;
    for (const auto& n : spec.channelnames) names += (names.empty() ? "" : ",") + n;
    // CMYK, or the inks of a colour-separated TIFF that the reader does not convert (its last
    // channel would otherwise pass for alpha).
    if (nch == 4 && (names == "C,M,Y,K" || spec.get_string_attribute("jpeg:ColorSpace") == "CMYK" ||
                     spec.get_int_attribute("tiff:PhotometricInterpretation", -1) == 5 || names.starts_with("ink")))
        fail(kExitData, path + ": CMYK images are not supported; convert to RGB first");

    // Three or four samples are colour only when they are: a gray TIFF's extra samples, or a
    // marked alpha among three channels, would otherwise pass for G and B.
    const int photometric = spec.get_int_attribute("tiff:PhotometricInterpretation", -1);
    if ((nch >= 3 && (photometric == 0 || photometric == 1)) || (nch == 3 && spec.alpha_channel >= 0))
        fail(kExitData, path + ": " + std::to_string(nch) + " channels (" + names + ") " +
                            (nch == 3 && spec.alpha_channel >= 0 ? "with alpha and only two others"
                                                                 : "of a gray image with extra samples") +
                            ": supported are gray, gray+alpha, RGB and RGBA");

    image.width = static_cast<std::uint32_t>(spec.width);
    image.height = static_cast<std::uint32_t>(spec.height);
    image.channels = nch;
    const bool has_alpha = nch == 2 || nch == 4;
    image.alpha_channel = -1;
    if (has_alpha) {
        // Two or four channels are gray or RGB with alpha. The channel the reader marks is alpha;
        // otherwise the last one if it is named alpha. OpenImageIO's TGA, GIF and SGI readers leave
        // the mark off for gray+alpha and name the channels by their defaults (R, G), so there a
        // second channel "G" is alpha too; elsewhere "G" is a plain second sample (an unspecified
        // TIFF extra sample, an EXR with R and G), like a depth "Z" or "channel3", and refused.
        const std::string last = spec.channelnames.size() == std::size_t(nch) ? spec.channelnames.back() : "";
        const std::string format = input->format_name();
        const bool alpha_name = last == "A" || last == "a" || last == "Alpha" || last == "alpha" ||
                                (nch == 2 && last == "G" && (format == "targa" || format == "gif" || format == "sgi"));
        if (spec.alpha_channel >= 0 && spec.alpha_channel < nch)
            image.alpha_channel = spec.alpha_channel;
        else if (alpha_name)
            image.alpha_channel = nch - 1;
        else
            fail(kExitData, path + ": " + std::to_string(nch) + " channels (" + names +
                                ") and none is alpha: supported are gray, gray+alpha, RGB and RGBA");
    }
    image.format_name = input->format_name();
    const int orientation = spec.get_int_attribute("Orientation", 1);
    image.orientation = orientation >= 1 && orientation <= 8 ? orientation : 1;
    if (image.format_name == "pnm") {
        const long maxval = pnm_maxval(path);
        if (maxval == 0) fail(kExitData, path + ": Netpbm header without a maxval of 1 to 65535 (0, signed or unreadable)");
        if (maxval > 65535) fail(kExitData, path + ": Netpbm maxval past 65535");
    }
    // Straight colour is what the tree sees and the writers store. OpenEXR stores associated
    // alpha by definition, a TIFF does unless marked unassociated (its reader marks the spec when
    // asked to keep such alpha as stored), and OpenImageIO 2.4 premultiplies WebP whatever it is
    // asked; every other reader returns the file's straight colour.
    const bool premultiplied =
        has_alpha && spec.get_int_attribute("oiio:UnassociatedAlpha", 0) == 0 &&
        (image.format_name == "openexr" || image.format_name == "tiff" ||
         (image.format_name == "webp" && OIIO::openimageio_version() < 20500));
    const OIIO::TypeDesc native = spec.format;
    const bool is8 = native == OIIO::TypeDesc::UINT8 && spec.channelformats.empty();
    const bool is16 = native == OIIO::TypeDesc::UINT16 && spec.channelformats.empty();
    image.bit_depth = is8 ? 8 : 16;
    image.from_float = !is8 && !is16;

    std::vector<std::uint16_t>& samples = image.samples;
    if (image.from_float) {
        std::vector<float> values;
        read_pixels(*input, path, OIIO::TypeDesc::FLOAT, values);
        for (float v : values)
            if (!std::isfinite(v)) fail(kExitData, path + ": image holds NaN or infinite samples");
        if (premultiplied) unpremultiply(values, nch, image.alpha_channel);
        // Colour over [min(0, lo), max(1, hi)] of the colour samples; alpha over [0, 1] (clamped),
        // so that opaque stays opaque whatever the colour range.
        double lo = 0.0, hi = 1.0;
        for (std::size_t i = 0; i < values.size(); ++i)
            if (int(i % std::size_t(nch)) != image.alpha_channel) {
                lo = std::min(lo, double(values[i]));
                hi = std::max(hi, double(values[i]));
            }
        image.float_lo = lo;
        image.float_hi = hi;
        samples.resize(values.size());
        for (std::size_t i = 0; i < values.size(); ++i) {
            const bool is_alpha = int(i % std::size_t(nch)) == image.alpha_channel;
            const double unit = is_alpha ? double(values[i]) : (values[i] - lo) / (hi - lo);
            samples[i] = static_cast<std::uint16_t>(std::clamp(std::lround(unit * 65535.0), 0L, 65535L));
        }
    } else if (is8) {
        std::vector<std::uint8_t> bytes;
        read_pixels(*input, path, OIIO::TypeDesc::UINT8, bytes);
        if (premultiplied) unpremultiply(bytes, nch, image.alpha_channel);
        samples.assign(bytes.begin(), bytes.end());
    } else {
        read_pixels(*input, path, OIIO::TypeDesc::UINT16, samples);
        if (premultiplied) unpremultiply(samples, nch, image.alpha_channel);
    }
    // Some readers (JPEG, TIFF) fill the rows of a truncated file and still report success,
    // leaving the reason as a pending error: a damaged image, not a short one.
    if (input->has_error()) fail(kExitData, path + ": damaged image: " + pixel_error(*input));
    input->close();
}

// An output format that cannot hold the image is refused, never written with something lost:
// PNG, TIFF and EXR hold every image splinetree makes; the other writers only 8-bit images
// without alpha (their own compression aside), and float images only EXR. A writer that makes
// no file (the terminal viewer) is refused too, and so is gray+alpha outside PNG, TIFF and EXR:
// OpenImageIO's DPX writer aborts the process on two channels.
// The largest side a writer's library takes; past it libjpeg ends the process with a bare line,
// and libpng (its default user limit) fails after printing its own.
std::uint32_t max_side(const std::string& writer) {
    if (writer == "jpeg") return 65500;
    if (writer == "png") return 1000000;
    if (writer == "webp") return 16383;
    if (writer == "gif" || writer == "targa" || writer == "sgi") return 65535;
    if (writer == "ico") return 256;
    return std::numeric_limits<std::uint32_t>::max();
}

void check_writable(const std::string& writer, const std::string& shown, std::uint32_t width, std::uint32_t height,
                    int channels, std::uint8_t bit_depth, bool has_alpha, bool from_float) {
    const bool full = writer == "png" || writer == "tiff" || writer == "openexr";
    const std::string use = " (write .png, .tif or .exr)";
    if (writer == "term" || writer == "null") fail(kExitUsage, shown + ": the " + writer + " writer makes no image file");
    const std::string size = std::to_string(width) + " x " + std::to_string(height);
    if (std::max(width, height) > max_side(writer))
        fail(kExitUsage, shown + ": " + writer + " output holds at most " + std::to_string(max_side(writer)) +
                             " pixels a side, and the image is " + size + " (write .tif or .exr)");
    // OpenImageIO 2.4's JPEG 2000 writer writes a file without its start marker (unreadable,
    // reported as success) when a side is below 32.
    if (writer == "jpeg2000" && std::min(width, height) < 32)
        fail(kExitUsage, shown + ": jpeg2000 output needs at least 32 pixels a side here (OpenImageIO " +
                             OIIO_VERSION_STRING + " writes an unreadable file below that), and the image is " + size +
                             use);
    if (full) return;
    if (from_float) fail(kExitUsage, shown + ": a float image needs .exr (" + writer + " would clip its range)");
    if (has_alpha || channels == 2 || channels == 4)
        fail(kExitUsage, shown + ": " + writer + " output would drop or garble the alpha channel" + use);
    if (writer == "pnm") {
        // The PNM writer picks P5 (gray) or P6 (colour) by the channel count, whatever the
        // extension says: a colour .pgm or a gray .ppm would be the other kind under its name.
        std::string ext = std::filesystem::path(shown).extension().string();
        for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
        if (ext == ".pbm") fail(kExitUsage, shown + ": PBM holds 1-bit bitmaps: write .pgm (gray) or .ppm (colour)");
        if (ext == ".pgm" && channels != 1) fail(kExitUsage, shown + ": PGM holds gray images, and this one is colour: write .ppm");
        if (ext == ".ppm" && channels != 3) fail(kExitUsage, shown + ": PPM holds colour images, and this one is gray: write .pgm");
    }
    if (bit_depth == 16) {
        // OpenImageIO before 2.5 garbles 16-bit PNM samples on write (most pixels off, some by
        // the full range).
        if (writer == "pnm" && OIIO::openimageio_version() < 20500)
            fail(kExitUsage, shown + ": 16-bit PNM output is lossy in OpenImageIO " + OIIO_VERSION_STRING +
                                 " (its writer garbles the samples): write PNG or TIFF for 16 bits");
        if (writer != "pnm" && writer != "sgi" && writer != "dpx")
            fail(kExitUsage, shown + ": " + writer + " output would cut the 16-bit samples to 8 bits" + use);
    }
}

// All of `bytes` into `file` (created or truncated), every write checked.
void write_bytes(const std::string& file, const std::string& shown, const std::vector<unsigned char>& bytes) {
    const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) fail(kExitCantCreate, shown + ": cannot create: " + std::strerror(errno));
    if (!write_all(fd, bytes.data(), bytes.size())) {
        const int err = errno;
        ::close(fd);
        fail(kExitIo, shown + ": write failed: " + std::strerror(err));
    }
    if (::close(fd) != 0) fail(kExitIo, shown + ": write failed: " + std::strerror(errno));
}

void write_raw(const std::string& file, const std::string& shown, std::uint32_t width, std::uint32_t height,
               int channels, std::uint8_t bit_depth, const std::vector<std::uint16_t>& samples,
               const ImageWriteOptions& how) {
    const double float_lo = how.float_lo, float_hi = how.float_hi;
    const bool from_float = how.from_float, last_is_alpha = how.last_is_alpha;
    const int orientation = how.orientation;
    auto output = OIIO::ImageOutput::create(file);
    if (!output) fail(kExitCantCreate, shown + ": no image writer for this file extension");
    const std::string writer = output->format_name();
    check_writable(writer, shown, width, height, channels, bit_depth, last_is_alpha, from_float);
    const bool is_float_format = writer == "openexr";
    const int max_value = bit_depth == 8 ? 255 : 65535;
    // Half floats end at 65504: a wider float range is written in 32-bit floats.
    const bool wide = from_float && std::max(std::abs(float_lo), std::abs(float_hi)) > 65504.0;
    OIIO::TypeDesc type = is_float_format ? (wide ? OIIO::TypeDesc::FLOAT : OIIO::TypeDesc::HALF)
                                          : (bit_depth == 8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::UINT16);
    OIIO::ImageSpec spec(int(width), int(height), channels, type);
    if (last_is_alpha) spec.alpha_channel = channels - 1;
    if (last_is_alpha && channels == 2) spec.channelnames = {"Y", "A"};
    // Samples are straight (not premultiplied); OpenEXR stores associated alpha by definition, so
    // for it the colour is premultiplied below instead.
    if (!is_float_format) spec.attribute("oiio:UnassociatedAlpha", 1);
    // Writers that size their samples from this attribute (PNM) would write 16-bit data as 8-bit.
    if (!is_float_format) spec.attribute("oiio:BitsPerSample", bit_depth == 8 ? 8 : 16);
    // zlib level 3: 2.3x faster than the default 6 for ~7% larger files (rebuilt images are
    // previews and pipeline outputs; the container is the archive).
    spec.attribute("png:compressionLevel", 3);
    // The TIFF and EXR writers stamp the current time unless given one: the same render would
    // differ byte for byte from run to run. The time is SOURCE_DATE_EPOCH's when set (the
    // reproducible-builds convention), else the epoch. (Other writers add none unless given one.)
    if (writer == "tiff" || writer == "openexr") spec.attribute("DateTime", reproducible_date_time());
    // The input's display orientation (a phone photo's EXIF tag): the pixels are kept as stored.
    if (orientation >= 2 && orientation <= 8) spec.attribute("Orientation", orientation);
    // Writers that take an IOProxy encode into memory, and the bytes are written here with every
    // write checked: OpenImageIO's PNG writer ignores a failed write (a full disk left a
    // truncated file and a success).
    std::vector<unsigned char> encoded;
    OIIO::Filesystem::IOVecOutput memory(encoded);
    const bool in_memory = output->supports("ioproxy") && output->set_ioproxy(&memory);
    if (!output->open(file, spec)) fail(kExitCantCreate, shown + ": cannot create: " + one_line(output->geterror()));
    bool ok;
    if (is_float_format) {
        std::vector<float> values(samples.size());
        for (std::size_t i = 0; i < samples.size(); ++i) {
            const double unit = samples[i] / double(max_value);
            const bool is_alpha = last_is_alpha && (i % channels) == std::size_t(channels - 1);
            values[i] = float(from_float && !is_alpha ? float_lo + unit * (float_hi - float_lo) : unit);
        }
        if (last_is_alpha)
            for (std::size_t p = 0; p < values.size(); p += std::size_t(channels))
                for (int c = 0; c + 1 < channels; ++c) values[p + std::size_t(c)] *= values[p + std::size_t(channels - 1)];
        ok = output->write_image(OIIO::TypeDesc::FLOAT, values.data());
    } else if (bit_depth == 8) {
        std::vector<std::uint8_t> bytes(samples.begin(), samples.end());
        ok = output->write_image(OIIO::TypeDesc::UINT8, bytes.data());
    } else {
        ok = output->write_image(OIIO::TypeDesc::UINT16, samples.data());
    }
    ok = output->close() && ok;
    if (!ok) fail(kExitIo, shown + ": write failed: " + one_line(output->geterror()));
    if (in_memory) write_bytes(file, shown, encoded);
}

constexpr ImageBackend kBackend{kImageBackendAbi, read_raw, write_raw};

}  // namespace
}  // namespace spt

extern "C" const spt::ImageBackend* spt_image_backend() { return &spt::kBackend; }
