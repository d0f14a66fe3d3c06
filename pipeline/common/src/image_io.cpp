#include "spt/image_io.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include <OpenImageIO/imageio.h>
#include <xxhash.h>

#include "spt/errors.hpp"

namespace spt {
namespace {

std::string one_line(std::string text) {
    std::replace(text.begin(), text.end(), '\n', ' ');
    while (!text.empty() && text.back() == ' ') text.pop_back();
    return text.empty() ? "unknown error" : text;
}

void require_input_file(const std::string& path) {
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(status)) fail(kExitNoInput, path + ": no such file");
    if (std::filesystem::is_directory(status)) fail(kExitNoInput, path + ": is a directory, not an image");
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

int clamp_round(double v, int max_value) {
    return static_cast<int>(std::clamp(std::lround(v), 0L, static_cast<long>(max_value)));
}

}  // namespace

void rgb_to_ycbcr(int r, int g, int b, int max_value, std::uint16_t& y, std::uint16_t& cb, std::uint16_t& cr) {
    const double half = (max_value + 1) / 2.0;
    y = static_cast<std::uint16_t>(clamp_round(0.299 * r + 0.587 * g + 0.114 * b, max_value));
    cb = static_cast<std::uint16_t>(clamp_round(half - 0.168736 * r - 0.331264 * g + 0.5 * b, max_value));
    cr = static_cast<std::uint16_t>(clamp_round(half + 0.5 * r - 0.418688 * g - 0.081312 * b, max_value));
}

void ycbcr_to_rgb(int y, int cb, int cr, int max_value, std::uint16_t& r, std::uint16_t& g, std::uint16_t& b) {
    const double half = (max_value + 1) / 2.0;
    const double db = cb - half, dr = cr - half;
    r = static_cast<std::uint16_t>(clamp_round(y + 1.402 * dr, max_value));
    g = static_cast<std::uint16_t>(clamp_round(y - 0.344136 * db - 0.714136 * dr, max_value));
    b = static_cast<std::uint16_t>(clamp_round(y + 1.772 * db, max_value));
}

PlaneImage read_image(const std::string& path, const ImageReadOptions& options) {
    require_input_file(path);
    // Keep alpha unassociated, as stored: OIIO would otherwise premultiply colour by alpha.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    const QuietStderr quiet;
    auto input = OIIO::ImageInput::open(path, &config);
    if (!input) fail(kExitData, path + ": not a readable image: " + one_line(OIIO::geterror()));
    const OIIO::ImageSpec& spec = input->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.depth != 1)
        fail(kExitData, path + ": unsupported image geometry");
    if (spec.deep) fail(kExitData, path + ": deep images are not supported");
    const std::uint64_t pixels = std::uint64_t(spec.width) * std::uint64_t(spec.height);
    if (pixels > options.max_pixels)
        fail(kExitData, path + ": " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                            " pixels exceeds --max-pixels " + std::to_string(options.max_pixels));
    const int nch = spec.nchannels;
    if (nch < 1 || nch > 4) fail(kExitData, path + ": " + std::to_string(nch) + " channels (supported: 1 to 4)");
    if (nch == 4) {
        std::string names;
        for (const auto& n : spec.channelnames) names += n;
        if (names == "CMYK" || spec.get_string_attribute("jpeg:ColorSpace") == "CMYK")
            fail(kExitData, path + ": CMYK images are not supported; convert to RGB first");
    }

    PlaneImage image;
    image.width = static_cast<std::uint32_t>(spec.width);
    image.height = static_cast<std::uint32_t>(spec.height);
    image.source_format = input->format_name();
    const OIIO::TypeDesc native = spec.format;
    const bool is8 = native == OIIO::TypeDesc::UINT8 && spec.channelformats.empty();
    const bool is16 = native == OIIO::TypeDesc::UINT16 && spec.channelformats.empty();
    image.bit_depth = is8 ? 8 : 16;
    image.from_float = !is8 && !is16;
    const int max_value = is8 ? 255 : 65535;

    std::vector<std::uint16_t> samples(pixels * nch);
    if (image.from_float) {
        std::vector<float> values(pixels * nch);
        if (!input->read_image(0, 0, 0, nch, OIIO::TypeDesc::FLOAT, values.data()))
            fail(kExitData, path + ": cannot read pixels: " + one_line(input->geterror()));
        double lo = 0.0, hi = 1.0;
        for (float v : values) {
            if (!std::isfinite(v)) fail(kExitData, path + ": image holds NaN or infinite samples");
            lo = std::min(lo, double(v));
            hi = std::max(hi, double(v));
        }
        image.float_lo = lo;
        image.float_hi = hi;
        for (std::size_t i = 0; i < values.size(); ++i)
            samples[i] = static_cast<std::uint16_t>(clamp_round((values[i] - lo) / (hi - lo) * 65535.0, 65535));
    } else if (is8) {
        std::vector<std::uint8_t> bytes(pixels * nch);
        if (!input->read_image(0, 0, 0, nch, OIIO::TypeDesc::UINT8, bytes.data()))
            fail(kExitData, path + ": cannot read pixels: " + one_line(input->geterror()));
        std::copy(bytes.begin(), bytes.end(), samples.begin());
    } else {
        if (!input->read_image(0, 0, 0, nch, OIIO::TypeDesc::UINT16, samples.data()))
            fail(kExitData, path + ": cannot read pixels: " + one_line(input->geterror()));
    }
    input->close();

    const bool has_alpha = nch == 2 || nch == 4;
    const int alpha = has_alpha ? (spec.alpha_channel >= 0 ? spec.alpha_channel : nch - 1) : -1;
    int colour[3], ncolour = 0;
    for (int c = 0; c < nch; ++c)
        if (c != alpha) colour[ncolour++] = c;

    auto plane_of = [&](int c) {
        std::vector<std::uint16_t> plane(pixels);
        for (std::uint64_t p = 0; p < pixels; ++p) plane[p] = samples[p * nch + c];
        return plane;
    };
    if (ncolour == 1) {
        image.names.push_back("gray");
        image.planes.push_back(plane_of(colour[0]));
    } else {
        std::vector<std::uint16_t> y(pixels), cb(pixels), cr(pixels);
        for (std::uint64_t p = 0; p < pixels; ++p) {
            const std::uint16_t* s = &samples[p * nch];
            rgb_to_ycbcr(s[colour[0]], s[colour[1]], s[colour[2]], max_value, y[p], cb[p], cr[p]);
        }
        if (options.to_gray) {
            image.names.push_back("gray");
            image.planes.push_back(std::move(y));
        } else {
            image.names = {"Y", "Cb", "Cr"};
            image.planes.push_back(std::move(y));
            image.planes.push_back(std::move(cb));
            image.planes.push_back(std::move(cr));
        }
    }
    if (has_alpha) {
        image.names.push_back("A");
        image.planes.push_back(plane_of(alpha));
    }
    image.color_model = std::string(image.names[0] == "gray" ? "gray" : "ycbcr") + (has_alpha ? "+alpha" : "");
    return image;
}

std::vector<std::uint16_t> planes_to_interleaved(const PlaneImage& image, int* channels_out) {
    const std::uint64_t pixels = std::uint64_t(image.width) * image.height;
    const bool colour = image.names.size() >= 3 && image.names[0] == "Y";
    const bool alpha = !image.names.empty() && image.names.back() == "A";
    const int channels = (colour ? 3 : 1) + (alpha ? 1 : 0);
    const int max_value = image.bit_depth == 8 ? 255 : 65535;
    std::vector<std::uint16_t> out(pixels * channels);
    for (std::uint64_t p = 0; p < pixels; ++p) {
        std::uint16_t* o = &out[p * channels];
        if (colour)
            ycbcr_to_rgb(image.planes[0][p], image.planes[1][p], image.planes[2][p], max_value, o[0], o[1], o[2]);
        else
            o[0] = image.planes[0][p];
        if (alpha) o[channels - 1] = image.planes.back()[p];
    }
    *channels_out = channels;
    return out;
}

void write_image(const std::string& path, std::uint32_t width, std::uint32_t height, int channels,
                 std::uint8_t bit_depth, const std::vector<std::uint16_t>& samples, double float_lo,
                 double float_hi, bool from_float) {
    if (path == "-") fail(kExitUsage, "image output needs a file path, not '-'");
    namespace fs = std::filesystem;
    const fs::path target(path);
    // Keep the extension last: OIIO picks the writer from it. (Appending piecewise also avoids
    // a GCC 12 false -Wrestrict on chained string concatenation.)
    std::string temp_name = ".";
    temp_name += target.stem().string();
    temp_name += ".tmp";
    temp_name += std::to_string(::getpid());
    temp_name += target.extension().string();
    const fs::path temp = target.parent_path() / temp_name;
    auto output = OIIO::ImageOutput::create(temp.string());
    if (!output) fail(kExitCantCreate, path + ": no image writer for this file extension");
    const bool is_float_format = std::string(output->format_name()) == "openexr";
    const int max_value = bit_depth == 8 ? 255 : 65535;
    OIIO::TypeDesc type = is_float_format ? OIIO::TypeDesc::HALF
                                          : (bit_depth == 8 ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::UINT16);
    OIIO::ImageSpec spec(int(width), int(height), channels, type);
    if (channels == 2 || channels == 4) spec.alpha_channel = channels - 1;
    if (channels == 2) spec.channelnames = {"Y", "A"};
    spec.attribute("oiio:UnassociatedAlpha", 1);  // samples are straight (not premultiplied)
    if (!output->open(temp.string(), spec)) fail(kExitCantCreate, path + ": cannot create: " + one_line(output->geterror()));
    bool ok;
    if (is_float_format) {
        std::vector<float> values(samples.size());
        for (std::size_t i = 0; i < samples.size(); ++i) {
            const double unit = samples[i] / double(max_value);
            const bool is_alpha = (channels == 2 || channels == 4) && (i % channels) == std::size_t(channels - 1);
            values[i] = float(from_float && !is_alpha ? float_lo + unit * (float_hi - float_lo) : unit);
        }
        ok = output->write_image(OIIO::TypeDesc::FLOAT, values.data());
    } else if (bit_depth == 8) {
        std::vector<std::uint8_t> bytes(samples.begin(), samples.end());
        ok = output->write_image(OIIO::TypeDesc::UINT8, bytes.data());
    } else {
        ok = output->write_image(OIIO::TypeDesc::UINT16, samples.data());
    }
    ok = output->close() && ok;
    if (!ok) {
        std::error_code ec;
        fs::remove(temp, ec);
        fail(kExitIo, path + ": write failed: " + one_line(output->geterror()));
    }
    std::error_code ec;
    fs::rename(temp, target, ec);
    if (ec) {
        fs::remove(temp, ec);
        fail(kExitCantCreate, path + ": cannot rename into place");
    }
}

std::string file_content_hash(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(kExitNoInput, path + ": cannot open");
    XXH64_state_t* state = XXH64_createState();
    XXH64_reset(state, 0);
    std::vector<char> buffer(1 << 16);
    while (in) {
        in.read(buffer.data(), std::streamsize(buffer.size()));
        XXH64_update(state, buffer.data(), std::size_t(in.gcount()));
    }
    const XXH64_hash_t hash = XXH64_digest(state);
    XXH64_freeState(state);
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(hash));
    return text;
}

}  // namespace spt
