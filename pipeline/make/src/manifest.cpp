// Manifest parsing, input expansion, option canonicalization, hashing.
#include <fcntl.h>
#include <glob.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <sys/stat.h>
#include <xxhash.h>

#include "spt/errors.hpp"
#include "spt/json_read.hpp"
#include "spt/make.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace spt::make {

std::uint64_t hash_bytes(const void* data, std::size_t size, std::uint64_t seed) { return XXH64(data, size, seed); }

std::uint64_t hash_file(const std::string& path, std::uint64_t* size_out) {
    // O_NONBLOCK: opening a FIFO would otherwise wait for a writer (the run hung); it is refused
    // like the image reader refuses it. Regular files ignore the flag.
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0) {
        const int err = errno;  // cannot read the input (66), as the stages say, or another I/O error
        fail(err == ENOENT || err == EACCES || err == ENOTDIR ? kExitNoInput : kExitIo, path + ": cannot open: " + std::strerror(err));
    }
    struct stat st {};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        ::close(fd);
        fail(kExitNoInput, path + ": not a regular file (a pipe or a device)");
    }
    XXH64_state_t* state = XXH64_createState();
    XXH64_reset(state, 0);
    std::vector<char> buffer(1 << 20);
    std::uint64_t total = 0;
    for (;;) {
        const ssize_t n = ::read(fd, buffer.data(), buffer.size());
        if (n < 0) {
            if (errno == EINTR) continue;
            const int err = errno;
            XXH64_freeState(state);
            ::close(fd);
            fail(kExitIo, path + ": read error: " + std::strerror(err));
        }
        if (n == 0) break;
        XXH64_update(state, buffer.data(), std::size_t(n));
        total += std::uint64_t(n);
    }
    ::close(fd);
    const std::uint64_t h = XXH64_digest(state);
    XXH64_freeState(state);
    if (size_out) *size_out = total;
    return h;
}

std::string file_identity(const std::string& path) {
    std::error_code ec;
    fs::path abs = fs::absolute(path, ec);
    if (ec) return fs::path(path).lexically_normal().string();
    abs = abs.lexically_normal();
    const fs::path folder = fs::weakly_canonical(abs.parent_path(), ec);
    return ec ? abs.string() : (folder / abs.filename()).string();
}

std::string hex16(std::uint64_t v) {
    static const char* digits = "0123456789abcdef";
    std::string s(16, '0');
    for (int i = 15; i >= 0; --i, v >>= 4) s[std::size_t(i)] = digits[v & 15];
    return s;
}

namespace {

[[noreturn]] void bad(const std::string& source, const std::string& where, const std::string& what) {
    fail(kExitData, source + ": " + where + ": " + what);
}

std::string resolve(const std::string& base, const std::string& p) {
    if (p.empty() || fs::path(p).is_absolute() || base.empty()) return p;
    return (fs::path(base) / p).lexically_normal().string();
}

// `text` matched literally by glob(3): its metacharacters (and the escape itself) behind a backslash.
std::string glob_escape(const std::string& text) {
    std::string out;
    for (char c : text) {
        if (c == '*' || c == '?' || c == '[' || c == '\\') out += '\\';
        out += c;
    }
    return out;
}

// As resolve(), for a glob pattern: the manifest's folder is a literal part, the pattern is not.
std::string resolve_pattern(const std::string& base, const std::string& p) {
    if (p.empty() || fs::path(p).is_absolute() || base.empty()) return p;
    return (fs::path(glob_escape(base)) / p).lexically_normal().string();
}

// Sets an input's path and glob pattern from the manifest's text.
void set_input_path(InputSpec& in, const std::string& base, const std::string& given) {
    in.path = resolve(base, given);
    in.pattern = resolve_pattern(base, given);
}

void check_options(const json& o, const std::string& source, const std::string& where) {
    if (!o.is_object()) bad(source, where, "must be an object of option names");
    for (const auto& [k, v] : o.items()) {
        bool ok = !k.empty() && k[0] >= 'a' && k[0] <= 'z';
        for (char c : k) ok = ok && ((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-');
        if (!ok) bad(source, where + "/" + k, "option names are lower-case long flags without dashes, e.g. \"min-area\"");
        static const std::set<std::string> reserved = {"output", "o", "threads", "j", "quiet", "q", "help", "version", "timing",
                                                    "check-options"};
        if (reserved.count(k)) bad(source, where + "/" + k, "is set by the driver");
        if (!(v.is_boolean() || v.is_number() || v.is_string()))
            bad(source, where + "/" + k, "value must be a boolean, number or string");
    }
}

const std::set<std::string> kImageExtensions = {".png", ".jpg", ".jpeg", ".tif", ".tiff", ".pgm", ".ppm", ".pnm", ".pbm",
                                                ".bmp", ".exr", ".webp", ".gif", ".hdr", ".tga", ".dpx", ".jp2"};

bool is_image_name(const fs::path& p) {
    std::string e = p.extension().string();
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return kImageExtensions.count(e) > 0;
}

// A metacharacter of glob(3) that is not escaped.
bool has_wildcard(const std::string& pattern) {
    for (std::size_t i = 0; i < pattern.size(); ++i) {
        if (pattern[i] == '\\') ++i;
        else if (pattern[i] == '*' || pattern[i] == '?' || pattern[i] == '[') return true;
    }
    return false;
}

// A glob's matches that are images to encode: regular files (or links to them), not folders
// (the driver's own output folder among them), sockets or FIFOs.
bool is_file(const std::string& path) {
    std::error_code ec;
    return fs::is_regular_file(path, ec);
}

}  // namespace

Manifest parse_manifest(const json& doc, const std::string& source, const std::string& base_dir) {
    Manifest m;
    m.source = source;
    if (!doc.is_object()) bad(source, "/", "a manifest is a JSON object");
    static const std::set<std::string> known = {"$schema", "version", "inputs", "output", "cache", "encode", "edits",
                                                "reconstruct", "icicle", "outputs"};
    for (const auto& [k, v] : doc.items())
        if (!known.count(k)) bad(source, "/" + k, "unknown key");
    if (doc.contains("version") && !(doc["version"].is_number_integer() && doc["version"].get<int>() == 1))
        bad(source, "/version", "only version 1 is known");
    if (!doc.contains("inputs") || !doc["inputs"].is_array() || doc["inputs"].empty())
        bad(source, "/inputs", "a non-empty array of inputs is required");
    int index = 0;
    for (const auto& e : doc["inputs"]) {
        const std::string where = "/inputs/" + std::to_string(index++);
        InputSpec in;
        if (e.is_string()) {
            set_input_path(in, base_dir, e.get<std::string>());
        } else if (e.is_object()) {
            int kinds = 0;
            for (const auto& [k, v] : e.items()) {
                if (k == "path" || k == "folder" || k == "glob" || k == "list") {
                    if (!v.is_string() || v.get<std::string>().empty()) bad(source, where + "/" + k, "must be a non-empty string");
                    ++kinds;
                    set_input_path(in, base_dir, v.get<std::string>());
                    in.kind = k == "path" ? InputSpec::File : k == "folder" ? InputSpec::Folder : k == "glob" ? InputSpec::Glob : InputSpec::List;
                } else if (k == "recursive") {
                    if (!v.is_boolean()) bad(source, where + "/recursive", "must be a boolean");
                    in.recursive = v.get<bool>();
                } else if (k == "encode") {
                    check_options(v, source, where + "/encode");
                    in.encode = v;
                } else {
                    bad(source, where + "/" + k, "unknown key (known: path, folder, glob, list, recursive, encode)");
                }
            }
            if (kinds != 1) bad(source, where, "needs exactly one of path, folder, glob, list");
        } else {
            bad(source, where, "an input is a string or an object");
        }
        m.inputs.push_back(in);
    }
    if (doc.contains("output")) {
        if (!doc["output"].is_string()) bad(source, "/output", "must be a string");
        m.out_dir = resolve(base_dir, doc["output"].get<std::string>());
    }
    if (doc.contains("cache")) {
        if (!doc["cache"].is_string()) bad(source, "/cache", "must be a string");
        m.cache_dir = resolve(base_dir, doc["cache"].get<std::string>());
    }
    if (doc.contains("encode")) {
        check_options(doc["encode"], source, "/encode");
        m.encode = doc["encode"];
    }
    if (doc.contains("edits")) {
        if (!doc["edits"].is_array()) bad(source, "/edits", "must be an array of edit script paths");
        for (std::size_t i = 0; i < doc["edits"].size(); ++i) {
            const auto& s = doc["edits"][i];
            if (!s.is_string() || s.get<std::string>().empty()) bad(source, "/edits/" + std::to_string(i), "must be a path");
            m.edits.push_back(resolve(base_dir, s.get<std::string>()));
        }
    }
    if (doc.contains("reconstruct")) {
        check_options(doc["reconstruct"], source, "/reconstruct");
        m.reconstruct = doc["reconstruct"];
    }
    if (doc.contains("icicle")) {
        check_options(doc["icicle"], source, "/icicle");
        m.icicle = doc["icicle"];
    }
    if (doc.contains("outputs")) {
        const json& o = doc["outputs"];
        if (!o.is_object()) bad(source, "/outputs", "must be an object");
        for (const auto& [k, v] : o.items()) {
            if (k == "containers" || k == "rebuilt" || k == "icicles") {
                if (!v.is_boolean()) bad(source, "/outputs/" + k, "must be a boolean");
                (k == "containers" ? m.containers : k == "rebuilt" ? m.rebuilt : m.icicles) = v.get<bool>();
            } else if (k == "report") {
                if (!v.is_string() || v.get<std::string>().empty()) bad(source, "/outputs/report", "must be a file name");
                m.report = v.get<std::string>();
            } else {
                bad(source, "/outputs/" + k, "unknown output (known: containers, rebuilt, icicles, report)");
            }
        }
    }
    return m;
}

Manifest load_manifest(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) fail(kExitNoInput, path + ": cannot open manifest: " + std::strerror(errno));
    json doc;
    try {
        doc = parse_json(in);
    } catch (const std::exception& e) {
        fail(kExitData, path + ": not valid JSON: " + json_error_text(e));
    }
    const std::string base = fs::path(path).parent_path().string();
    Manifest m = parse_manifest(doc, path, base.empty() ? "." : base);
    if (m.out_dir.empty()) m.out_dir = resolve(base.empty() ? "." : base, "out");
    return m;
}

std::vector<std::string> options_to_args(const json& options, const std::string& where) {
    std::vector<std::string> args;
    std::map<std::string, json> sorted;
    for (const auto& [k, v] : options.items()) sorted[k] = v;
    for (const auto& [k, v] : sorted) {
        if (v.is_boolean()) {
            if (v.get<bool>()) args.push_back("--" + k);
        } else if (v.is_string()) {
            args.push_back("--" + k);
            args.push_back(v.get<std::string>());
        } else if (v.is_number()) {
            args.push_back("--" + k);
            // One spelling per value, so that 1 and 1.0 give the same key.
            const double d = v.get<double>();
            const bool whole = v.is_number_float() && d == std::floor(d) && std::fabs(d) < 9.0e15;
            args.push_back(whole ? json(static_cast<long long>(d)).dump() : v.dump());
        } else {
            fail(kExitData, where + ": option " + k + " must be a boolean, number or string");
        }
    }
    return args;
}

std::vector<Image> expand_inputs(const Manifest& m) {
    std::vector<Image> images;
    std::map<std::string, std::size_t> seen;  // file_identity -> image
    auto add = [&](const std::string& path, const json& overrides) {
        // A path listed again (e.g. a folder, then one of its images with options, perhaps by its
        // absolute path): later options win, the first spelling names the image.
        if (auto it = seen.find(file_identity(path)); it != seen.end()) {
            for (const auto& [k, v] : overrides.items()) images[it->second].encode[k] = v;
            return;
        }
        seen.emplace(file_identity(path), images.size());
        Image im;
        im.path = fs::path(path).lexically_normal().string();
        im.name = fs::path(im.path).stem().string();
        im.encode = m.encode;
        for (const auto& [k, v] : overrides.items()) im.encode[k] = v;
        images.push_back(std::move(im));
    };
    // Errors name the manifest; the short form's come from the command line (main names the tool).
    const std::string where = m.source.empty() ? std::string("command line") : m.source;
    const std::string prefix = m.source.empty() ? std::string() : m.source + ": ";
    // Folders compared by identity too: "out/", "./out/." and a link to it are one folder.
    const auto folder = [](const std::string& dir) {
        if (dir.empty()) return std::string();
        std::error_code ec;
        fs::path p = fs::weakly_canonical(fs::absolute(dir), ec);
        if (ec) p = fs::absolute(dir).lexically_normal();
        std::string text = p.string();
        while (text.size() > 1 && text.back() == '/') text.pop_back();
        return text;
    };
    const std::string out_abs = folder(m.out_dir), cache_abs = folder(m.cache_dir);
    auto under = [](const std::string& abs, const std::string& dir) {
        return !dir.empty() && abs.size() > dir.size() && abs.compare(0, dir.size(), dir) == 0 &&
               (abs[dir.size()] == '/' || dir == "/");
    };
    for (const auto& in : m.inputs) {
        InputSpec::Kind kind = in.kind;
        const std::string pattern = in.pattern.empty() ? in.path : in.pattern;
        if (kind == InputSpec::Auto) {
            std::error_code ec;
            if (has_wildcard(pattern) && !fs::exists(in.path, ec)) kind = InputSpec::Glob;
            else if (fs::is_directory(in.path, ec)) kind = InputSpec::Folder;
            else kind = InputSpec::File;
        }
        std::vector<std::string> found;
        if (kind == InputSpec::File) {
            // A missing file is reported as that image's failure; a missing folder ("photos/")
            // names no image at all.
            std::error_code ec;
            if (fs::path(in.path).filename().empty() && !fs::exists(in.path, ec))
                fail(kExitNoInput, in.path + ": no such folder");
            found.push_back(in.path);
        } else if (kind == InputSpec::Folder) {
            std::error_code ec;
            if (!fs::is_directory(in.path, ec)) fail(kExitNoInput, in.path + ": not a folder");
            if (in.recursive) {
                for (auto it = fs::recursive_directory_iterator(in.path, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec))
                    if (it->is_regular_file() && is_image_name(it->path())) found.push_back(it->path().string());
            } else {
                for (auto it = fs::directory_iterator(in.path, ec); !ec && it != fs::directory_iterator(); it.increment(ec))
                    if (it->is_regular_file() && is_image_name(it->path())) found.push_back(it->path().string());
            }
            if (ec) fail(kExitIo, in.path + ": cannot list: " + ec.message());
        } else if (kind == InputSpec::Glob) {
            glob_t g{};
            const int rc = ::glob(pattern.c_str(), 0, nullptr, &g);
            if (rc == 0)
                for (std::size_t i = 0; i < g.gl_pathc; ++i)
                    if (is_file(g.gl_pathv[i])) found.push_back(g.gl_pathv[i]);
            globfree(&g);
            if (rc != 0 && rc != GLOB_NOMATCH) fail(kExitIo, in.path + ": glob failed");
        } else {
            std::ifstream list(in.path);
            if (!list) fail(kExitNoInput, in.path + ": cannot open list file: " + std::strerror(errno));
            const std::string base = fs::path(in.path).parent_path().string();
            std::string line;
            while (std::getline(list, line)) {
                while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t')) line.pop_back();
                std::size_t start = line.find_first_not_of(" \t");
                if (start == std::string::npos || line[start] == '#') continue;
                found.push_back(resolve(base.empty() ? "." : base, line.substr(start)));
            }
        }
        std::sort(found.begin(), found.end());
        for (const auto& f : found) {
            // Folders and globs never pick up the driver's own outputs (NAME.rebuilt.png, thumbnails)
            // when the output folder lies among the inputs, nor anything in its cache.
            if (kind != InputSpec::File && kind != InputSpec::List) {
                const std::string abs = file_identity(f);
                const std::string name = fs::path(f).filename().string();
                auto ends = [&](const std::string& suffix) {
                    return name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
                };
                if (under(abs, cache_abs)) continue;
                if (under(abs, out_abs) && (ends(".rebuilt.png") || ends(".icicle.png") || abs.find("/.splinetree-") != std::string::npos ||
                                            abs.find("_files/") != std::string::npos))
                    continue;
            }
            add(f, in.encode);
        }
    }
    std::sort(images.begin(), images.end(), [](const Image& a, const Image& b) { return a.path < b.path; });
    std::map<std::string, std::string> names;
    for (const auto& im : images) {
        auto [it, inserted] = names.emplace(im.name, im.path);
        if (!inserted)
            fail(kExitUsage, prefix + "inputs " + it->second + " and " + im.path + " share the name '" + im.name +
                                 "' (their outputs would collide)");
    }
    for (auto& im : images) {
        check_options(im.encode, where, im.path + ": encode");
        // The paper preset is encode's default: naming it is the same step (one cache key).
        if (const auto p = im.encode.find("preset"); p != im.encode.end() && *p == "paper") im.encode.erase(p);
    }
    return images;
}

}  // namespace spt::make
