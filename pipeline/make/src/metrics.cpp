// Pixels in, SSIM (Wang, Bovik, Sheikh, Simoncelli 2004) and thumbnails.
#include <unistd.h>

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "spt/errors.hpp"
#include "spt/oiio_read_name.hpp"
#include "spt/image_io.hpp"
#include "spt/make.hpp"

namespace spt::make {

Pixels read_pixels(const std::string& path) {
    if (!std::filesystem::exists(path)) fail(kExitNoInput, path + ": no such file");
    // Colour as stored (straight): OIIO would otherwise premultiply a PNG's colour by its alpha.
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    const OiioReadName name(path);
    auto in = OIIO::ImageInput::open(name.name(), &config);
    if (!in) fail(kExitData, path + ": cannot read image: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    Pixels p;
    p.width = spec.width;
    p.height = spec.height;
    p.channels = spec.nchannels;
    const bool wide = spec.format.basetype != OIIO::TypeDesc::UINT8 && spec.format.basetype != OIIO::TypeDesc::INT8;
    p.max_value = wide ? 65535.0 : 255.0;
    std::vector<std::uint16_t> raw(std::size_t(p.width) * std::size_t(p.height) * std::size_t(p.channels));
    if (!in->read_image(0, 0, 0, p.channels, OIIO::TypeDesc::UINT16, raw.data())) {
        const std::string why = in->geterror();
        fail(kExitData, path + ": cannot read image: " + why);
    }
    in->close();
    p.samples.resize(raw.size());
    // OIIO scales 8-bit to 16-bit by 257 exactly.
    const double scale = wide ? 1.0 : 1.0 / 257.0;
    for (std::size_t i = 0; i < raw.size(); ++i) p.samples[i] = std::round(raw[i] * scale);
    return p;
}

namespace {

// Separable Gaussian: sigma 1.5, radius 5 (11 taps), normalized (scipy's gaussian_filter with
// truncate 3.5, as skimage uses).
std::vector<double> gaussian_taps() {
    std::vector<double> w(11);
    double sum = 0;
    for (int i = 0; i < 11; ++i) {
        const double x = i - 5;
        w[std::size_t(i)] = std::exp(-0.5 * x * x / (1.5 * 1.5));
        sum += w[std::size_t(i)];
    }
    for (auto& v : w) v /= sum;
    return w;
}

}  // namespace

double ssim_plane(const double* a, const double* b, int width, int height, int stride, double data_range) {
    // Only windows fully inside the image are averaged (skimage crops (win - 1) / 2 = 5 px).
    if (width < 11 || height < 11) fail(kExitData, "SSIM needs images of at least 11x11 pixels");
    const auto w = gaussian_taps();
    const int ow = width - 10, oh = height - 10;
    // Horizontal pass over every row for the five maps, then vertical pass.
    const std::size_t rowsize = std::size_t(ow);
    std::vector<double> h(std::size_t(height) * rowsize * 5);
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < ow; ++x) {
            double ma = 0, mb = 0, aa = 0, bb = 0, ab = 0;
            for (int k = 0; k < 11; ++k) {
                const std::size_t idx = (std::size_t(y) * std::size_t(width) + std::size_t(x + k)) * std::size_t(stride);
                const double va = a[idx], vb = b[idx], wk = w[std::size_t(k)];
                ma += wk * va;
                mb += wk * vb;
                aa += wk * va * va;
                bb += wk * vb * vb;
                ab += wk * va * vb;
            }
            double* o = &h[(std::size_t(y) * rowsize + std::size_t(x)) * 5];
            o[0] = ma;
            o[1] = mb;
            o[2] = aa;
            o[3] = bb;
            o[4] = ab;
        }
    }
    const double c1 = (0.01 * data_range) * (0.01 * data_range);
    const double c2 = (0.03 * data_range) * (0.03 * data_range);
    double total = 0;
    for (int y = 0; y < oh; ++y) {
        for (int x = 0; x < ow; ++x) {
            double m[5] = {0, 0, 0, 0, 0};
            for (int k = 0; k < 11; ++k) {
                const double* v = &h[(std::size_t(y + k) * rowsize + std::size_t(x)) * 5];
                const double wk = w[std::size_t(k)];
                for (int c = 0; c < 5; ++c) m[c] += wk * v[c];
            }
            const double mu_a = m[0], mu_b = m[1];
            const double var_a = m[2] - mu_a * mu_a, var_b = m[3] - mu_b * mu_b, cov = m[4] - mu_a * mu_b;
            total += ((2 * mu_a * mu_b + c1) * (2 * cov + c2)) / ((mu_a * mu_a + mu_b * mu_b + c1) * (var_a + var_b + c2));
        }
    }
    return total / (double(ow) * double(oh));
}

double ssim(const Pixels& a, const Pixels& b, double data_range) {
    if (a.width != b.width || a.height != b.height || a.channels != b.channels)
        fail(kExitData, "SSIM of images of different shapes");
    double sum = 0;
    for (int c = 0; c < a.channels; ++c)
        sum += ssim_plane(a.samples.data() + c, b.samples.data() + c, a.width, a.height, a.channels, data_range);
    return sum / a.channels;
}

void write_thumbnail(const std::string& image, const std::string& out_png, int size) {
    const Pixels p = read_pixels(image);
    const int colour = p.channels >= 3 ? 3 : 1;
    const int scale = std::max(1, (std::max(p.width, p.height) + size - 1) / size);
    const int tw = std::max(1, p.width / scale), th = std::max(1, p.height / scale);
    std::vector<std::uint16_t> out(std::size_t(tw) * std::size_t(th) * std::size_t(colour));
    for (int y = 0; y < th; ++y)
        for (int x = 0; x < tw; ++x)
            for (int c = 0; c < colour; ++c) {
                double sum = 0;
                for (int dy = 0; dy < scale; ++dy)
                    for (int dx = 0; dx < scale; ++dx)
                        sum += p.samples[(std::size_t(y * scale + dy) * std::size_t(p.width) + std::size_t(x * scale + dx)) *
                                             std::size_t(p.channels) + std::size_t(c)];
                const double v = sum / (scale * scale) * 255.0 / p.max_value;
                out[(std::size_t(y) * std::size_t(tw) + std::size_t(x)) * std::size_t(colour) + std::size_t(c)] =
                    std::uint16_t(std::clamp(std::lround(v), 0l, 255l));
            }
    write_image(out_png, std::uint32_t(tw), std::uint32_t(th), colour, 8, out);
}

std::string base64_encode(const std::string& bytes) {
    static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes.size() + 2) / 3 * 4);
    std::size_t i = 0;
    for (; i + 2 < bytes.size(); i += 3) {
        const unsigned v = unsigned(std::uint8_t(bytes[i])) << 16 | unsigned(std::uint8_t(bytes[i + 1])) << 8 | std::uint8_t(bytes[i + 2]);
        out += table[v >> 18];
        out += table[(v >> 12) & 63];
        out += table[(v >> 6) & 63];
        out += table[v & 63];
    }
    if (i < bytes.size()) {
        unsigned v = unsigned(std::uint8_t(bytes[i])) << 16;
        if (i + 1 < bytes.size()) v |= unsigned(std::uint8_t(bytes[i + 1])) << 8;
        out += table[v >> 18];
        out += table[(v >> 12) & 63];
        out += i + 1 < bytes.size() ? table[(v >> 6) & 63] : '=';
        out += '=';
    }
    return out;
}

nlohmann::json image_metrics(const std::string& image, const std::string& rebuilt, int thumbnail_size,
                             const std::string& scratch_dir) {
    const Pixels a = read_pixels(image);
    const Pixels b = read_pixels(rebuilt);
    nlohmann::json j{{"width", a.width}, {"height", a.height}, {"channels", a.channels}};
    if (a.width == b.width && a.height == b.height && a.channels == b.channels && a.width >= 11 && a.height >= 11)
        j["ssim"] = std::round(ssim(a, b, a.max_value) * 1e6) / 1e6;
    else
        j["ssim"] = nullptr;
    const std::pair<const char*, const std::string*> thumbs[] = {{"thumbnail_input", &image}, {"thumbnail_rebuilt", &rebuilt}};
    int k = 0;
    for (const auto& [field, src] : thumbs) {
        const std::string png = (std::filesystem::path(scratch_dir) / (".thumb." + std::to_string(::getpid()) + "." + std::to_string(k++) + ".png")).string();
        write_thumbnail(*src, png, thumbnail_size);
        std::ifstream in(png, std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        std::error_code ec;
        std::filesystem::remove(png, ec);
        j[field] = base64_encode(bytes);
    }
    return j;
}

}  // namespace spt::make
