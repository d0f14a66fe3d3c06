#include "spt/image_io.hpp"

#include <dlfcn.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>

#include <xxhash.h>

#include "image_backend.hpp"
#include "spt/errors.hpp"
#include "spt/image_module.hpp"

namespace spt {
namespace {

void require_input_file(const std::string& path) {
    if (path == "-") fail(kExitUsage, "images cannot be read from stdin ('-'): give a file");
    std::error_code ec;
    const auto status = std::filesystem::status(path, ec);
    if (ec || !std::filesystem::exists(status)) fail(kExitNoInput, path + ": no such file");
    if (std::filesystem::is_directory(status)) fail(kExitNoInput, path + ": is a directory, not an image");
    // A pipe or a device would block or never end in the readers, which seek.
    if (!std::filesystem::is_regular_file(status)) fail(kExitNoInput, path + ": not a regular file (a pipe or a device)");
    // Unreadable (permissions): say so, with the input exit code, before a reader calls it no image.
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0) fail(kExitNoInput, path + ": cannot open: " + std::strerror(errno));
    ::close(fd);
}

// The OpenImageIO module, loaded on first use (see image_module.hpp for where it lives).
const ImageBackend& backend() {
    static const ImageBackend* loaded = [] {
        std::error_code ec;
        const std::string module = image_module_path(std::filesystem::read_symlink("/proc/self/exe", ec)).string();
        void* handle = ::dlopen(module.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (handle == nullptr) {
            const char* why = ::dlerror();
            fail(kExitIo, std::string("cannot load the image module: ") + (why ? why : module.c_str()));
        }
        using Entry = const ImageBackend* (*)();
        const auto entry = reinterpret_cast<Entry>(::dlsym(handle, "spt_image_backend"));
        const ImageBackend* b = entry != nullptr ? entry() : nullptr;
        if (b == nullptr || b->abi != kImageBackendAbi) fail(kExitIo, module + ": not a splinetree image module of this version");
        return b;
    }();
    return *loaded;
}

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

std::mutex& stderr_mutex() {
    static std::mutex m;
    return m;
}

namespace {

PlaneImage read_planes(const std::string& path, const ImageReadOptions& options) {
    require_input_file(path);
    note_input(path);
    RawImage raw;
    {
        const std::lock_guard quiet(stderr_mutex());
        backend().read(path, options.max_pixels, raw);
    }
    PlaneImage image;
    image.width = raw.width;
    image.height = raw.height;
    image.source_format = raw.format_name;
    image.orientation = raw.orientation;
    image.bit_depth = raw.bit_depth;
    image.from_float = raw.from_float;
    image.float_lo = raw.float_lo;
    image.float_hi = raw.float_hi;
    const int max_value = raw.bit_depth == 8 ? 255 : 65535;
    const int nch = raw.channels;
    const std::uint64_t pixels = std::uint64_t(raw.width) * raw.height;
    const std::vector<std::uint16_t>& samples = raw.samples;

    const int alpha = raw.alpha_channel;
    const bool has_alpha = alpha >= 0;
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

bool colour_planes(const std::vector<std::string>& names) { return names.size() >= 3 && names[0] == "Y"; }
bool alpha_plane(const std::vector<std::string>& names) { return !names.empty() && names.back() == "A"; }

}  // namespace

PlaneImage read_image(const std::string& path, const ImageReadOptions& options) {
    return naming_file(path, [&] { return read_planes(path, options); });
}

bool plane_is_written(const std::vector<std::string>& names, std::size_t i) {
    return i < (colour_planes(names) ? 3u : 1u) || (alpha_plane(names) && i + 1 == names.size());
}

std::vector<std::uint16_t> planes_to_interleaved(const PlaneImage& image, int* channels_out) {
    const std::uint64_t pixels = std::uint64_t(image.width) * image.height;
    const bool colour = colour_planes(image.names);
    const bool alpha = alpha_plane(image.names);
    const int channels = (colour ? 3 : 1) + (alpha ? 1 : 0);
    if (image.planes.size() != image.names.size() || image.planes.size() < std::size_t(channels))
        fail(kExitData, "no image planes to write (the container has no channels)");
    for (std::size_t i = 0; i < image.planes.size(); ++i)
        if (plane_is_written(image.names, i) && image.planes[i].size() != pixels)
            fail(kExitData, "image plane " + image.names[i] + " does not hold " + std::to_string(pixels) + " samples");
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

StagedFile stage_image(const std::string& path, std::uint32_t width, std::uint32_t height, int channels,
                       std::uint8_t bit_depth, const std::vector<std::uint16_t>& samples,
                       const ImageWriteOptions& how) {
    if (path == "-") fail(kExitUsage, "image output needs a file path, not '-'");
    namespace fs = std::filesystem;
    const OutputPlace place = output_place(path);
    const fs::path& target = place.target;
    // Keep the extension last: OIIO picks the writer from it. (Appending piecewise avoids a
    // GCC 12 false -Wrestrict on chained string concatenation.)
    std::string suffix = ".tmp";
    suffix += unique_temp_suffix();
    suffix += target.extension().string();
    const fs::path temp = place.temp_folder / temp_file_name(target.stem().string(), suffix);
    // Said of the output, before the writer names its temporary.
    std::error_code ec;
    if (fs::is_directory(target, ec)) fail(kExitCantCreate, path + ": is a folder");
    if (!fs::is_directory(place.temp_folder, ec))
        fail(kExitCantCreate, path + ": cannot create: folder " + place.temp_folder.string() + " does not exist");
    const bool durable = durable_writes() && !place.through;
    try {
        backend().write(temp.string(), path, width, height, channels, bit_depth, samples, how);
        // Durable like a container: the image's bytes before its rename, the folder after it.
        if (durable) {
            const int fd = ::open(temp.c_str(), O_RDONLY | O_CLOEXEC);
            const bool synced = fd >= 0 && ::fsync(fd) == 0;
            const int err = errno;
            if (fd >= 0) ::close(fd);
            if (!synced) fail(kExitIo, path + ": fsync failed: " + std::strerror(err));
        }
    } catch (...) {
        fs::remove(temp, ec);
        throw;
    }
    return StagedFile{temp.string(), target.string(), durable ? place.temp_folder.string() : std::string(), place.through};
}

void write_image(const std::string& path, std::uint32_t width, std::uint32_t height, int channels,
                 std::uint8_t bit_depth, const std::vector<std::uint16_t>& samples, const ImageWriteOptions& how) {
    commit_staged(stage_image(path, width, height, channels, bit_depth, samples, how));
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
