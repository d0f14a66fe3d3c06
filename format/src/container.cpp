// The .spt container: writer, reader and file helpers. Normative layout: format/SPEC.md.
#include "spt/container.hpp"
#include "spt/json_read.hpp"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <optional>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>
#include <zstd.h>

#include "spt/cp_codec.hpp"
#include "shared_splines.hpp"
#include "spt/errors.hpp"
#include "zstd_frame.hpp"

namespace spt {
namespace {

constexpr std::uint8_t kSignature[8] = {0x89, 'S', 'P', 'T', '\r', '\n', 0x1a, '\n'};
constexpr std::uint32_t kFlagZstd = 1;
constexpr std::uint32_t kKnownFlags = kFlagZstd;
// Required-feature bits (SPEC.md 2.1). Bit 0 (format 1.1): packed SPLN chunks of form 2.
constexpr std::uint64_t kFeatureSharedSplines = 1;
constexpr std::uint64_t kKnownFeatures = kFeatureSharedSplines;
// zstd level of chunk payloads: fast for intermediate files, stronger for archival (packed) ones.
constexpr int kChunkZstdLevelWork = 3, kChunkZstdLevelPacked = 9;
constexpr std::uint64_t kMaxRawLength = std::uint64_t{1} << 32;
constexpr int kMaxDegree = 3;
constexpr std::uint8_t kTreeHasPixelMap = 1;
// SPLN forms: float control points (work files); packed (format 1.0); packed with per-spline
// counts and references to identical parent splines (format 1.1, what writers write).
constexpr std::uint8_t kSplineFormFloat = 0, kSplineFormPacked = 1, kSplineFormShared = 2;
constexpr std::uint64_t kMaxPointsPerStoredByte = 4096;  // SPEC.md 5.5

// ---------------------------------------------------------------- little-endian writer

struct Writer {
    std::vector<std::uint8_t> out;

    template <class T>
    void put(T v) {
        static_assert(std::is_arithmetic_v<T>);
        std::uint8_t b[sizeof(T)];
        std::memcpy(b, &v, sizeof(T));
        if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
        const std::size_t at = out.size();
        out.resize(at + sizeof(T));
        std::memcpy(out.data() + at, b, sizeof(T));
    }
    template <class T>
    void put_array(const std::vector<T>& v) {
        if constexpr (std::endian::native == std::endian::little) {
            const auto* p = reinterpret_cast<const std::uint8_t*>(v.data());
            out.insert(out.end(), p, p + v.size() * sizeof(T));
        } else {
            for (const T& x : v) put(x);
        }
    }
    void put_bytes(std::span<const std::uint8_t> b) { out.insert(out.end(), b.begin(), b.end()); }
    void put_varint(std::uint64_t v) {  // LEB128
        for (; v >= 0x80; v >>= 7) out.push_back(static_cast<std::uint8_t>(v | 0x80));
        out.push_back(static_cast<std::uint8_t>(v));
    }
};

// ---------------------------------------------------------------- bounds-checked reader

struct Reader {
    std::span<const std::uint8_t> data;
    std::size_t pos = 0;
    std::string ctx;  // "<file>: <TYPE>"

    [[noreturn]] void bad(const std::string& what) const { fail(kExitData, ctx + ": " + what); }
    std::size_t remaining() const { return data.size() - pos; }

    template <class T>
    T get() {
        if (remaining() < sizeof(T)) bad("payload ends early");
        std::uint8_t b[sizeof(T)];
        std::memcpy(b, data.data() + pos, sizeof(T));
        if constexpr (std::endian::native == std::endian::big) std::reverse(b, b + sizeof(T));
        pos += sizeof(T);
        T v;
        std::memcpy(&v, b, sizeof(T));
        return v;
    }
    template <class T>
    std::vector<T> get_array(std::uint64_t n) {
        if (n > remaining() / sizeof(T)) bad("array of " + std::to_string(n) + " elements exceeds the payload");
        std::vector<T> v(static_cast<std::size_t>(n));
        if constexpr (std::endian::native == std::endian::little) {
            if (n) std::memcpy(v.data(), data.data() + pos, static_cast<std::size_t>(n) * sizeof(T));
            pos += static_cast<std::size_t>(n) * sizeof(T);
        } else {
            for (auto& x : v) x = get<T>();
        }
        return v;
    }
    std::span<const std::uint8_t> get_bytes(std::uint64_t n) {
        if (n > remaining()) bad("byte string exceeds the payload");
        auto s = data.subspan(pos, static_cast<std::size_t>(n));
        pos += static_cast<std::size_t>(n);
        return s;
    }
    // A LEB128 varint of at most 32 bits (`what` names it in errors).
    std::uint32_t get_varint32(const char* what) {
        std::uint64_t v = 0;
        for (int shift = 0;; shift += 7) {
            if (shift > 28) bad(std::string(what) + ": varint longer than 5 bytes");
            const std::uint8_t b = get<std::uint8_t>();
            v |= std::uint64_t{b & 0x7fu} << shift;
            if (!(b & 0x80)) break;
        }
        if (v > std::numeric_limits<std::uint32_t>::max()) bad(std::string(what) + ": varint exceeds 32 bits");
        return static_cast<std::uint32_t>(v);
    }
    void expect_end() const {
        if (pos != data.size()) bad(std::to_string(remaining()) + " trailing bytes in the payload");
    }
};

template <class T>
void store_le(std::uint8_t* p, T v) {
    for (std::size_t i = 0; i < sizeof(T); ++i) p[i] = static_cast<std::uint8_t>(static_cast<std::uint64_t>(v) >> (8 * i));
}
template <class T>
T load_le(const std::uint8_t* p) {
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < sizeof(T); ++i) v |= std::uint64_t{p[i]} << (8 * i);
    return static_cast<T>(v);
}

std::string printable_type(const std::uint8_t* t) {
    std::string s;
    for (int i = 0; i < 4; ++i) {
        if (t[i] >= 0x20 && t[i] < 0x7f) {
            s += static_cast<char>(t[i]);
        } else {
            static const char* hex = "0123456789abcdef";
            s += "\\x";
            s += hex[t[i] >> 4];
            s += hex[t[i] & 15];
        }
    }
    return s;
}

bool is_letter(std::uint8_t c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }
bool valid_type(const std::uint8_t* t) {
    if (!is_letter(t[0])) return false;
    for (int i = 1; i < 4; ++i)
        if (!is_letter(t[i]) && !(t[i] >= '0' && t[i] <= '9') && t[i] != ' ') return false;
    return true;
}

// ---------------------------------------------------------------- invariants (shared by writer and reader)

void check_offsets(const std::vector<std::uint32_t>& off, std::size_t expected_size, std::uint64_t end,
                   const char* what, const Reader& r) {
    if (off.size() != expected_size) r.bad(std::string(what) + ": has " + std::to_string(off.size()) + " entries, expected " + std::to_string(expected_size));
    if (off.front() != 0) r.bad(std::string(what) + ": does not start at 0");
    for (std::size_t i = 1; i < off.size(); ++i)
        if (off[i] < off[i - 1]) r.bad(std::string(what) + ": decreases at " + std::to_string(i));
    if (off.back() != end) r.bad(std::string(what) + ": ends at " + std::to_string(off.back()) + ", expected " + std::to_string(end));
}

void check_finite(const std::vector<float>& v, const char* what, const Reader& r) {
    for (std::size_t i = 0; i < v.size(); ++i)
        if (!std::isfinite(v[i])) r.bad(std::string(what) + "[" + std::to_string(i) + "] is not finite");
}

void check_tree(const Document& doc, const Channel& ch, const Reader& r) {
    const NodeArrays& t = ch.tree;
    const std::size_t n = t.parent.size();
    if (n > std::numeric_limits<std::uint32_t>::max()) r.bad("too many nodes");
    if (t.level.size() != n || t.area.size() != n || t.x0.size() != n || t.y0.size() != n || t.x1.size() != n ||
        t.y1.size() != n || t.perimeter.size() != n || t.depth.size() != n)
        r.bad("node arrays have different sizes");
    if (n > 0 && t.parent[0] != 0) r.bad("root parent is not 0");
    // An image of at least one pixel has a root: the tools that select or paste nodes rely on it.
    if (n == 0 && std::uint64_t{doc.width} * doc.height > 0) r.bad("channel " + ch.name + ": a tree without its root node");
    const std::uint32_t max_level = doc.bit_depth == 8 ? 255u : 65535u;
    for (std::size_t i = 0; i < n; ++i) {
        if (i > 0 && t.parent[i] >= i) r.bad("parent[" + std::to_string(i) + "] = " + std::to_string(t.parent[i]) + " is not < " + std::to_string(i));
        if (t.level[i] > max_level) r.bad("level[" + std::to_string(i) + "] exceeds the bit depth");
        if (t.x0[i] > t.x1[i] || t.x1[i] > doc.width || t.y0[i] > t.y1[i] || t.y1[i] > doc.height)
            r.bad("bbox of node " + std::to_string(i) + " is outside the image");
    }
    if (!ch.pixel_node.empty()) {
        if (ch.pixel_node.size() != std::uint64_t{doc.width} * doc.height)
            r.bad("pixel map has " + std::to_string(ch.pixel_node.size()) + " entries, width*height is " +
                  std::to_string(std::uint64_t{doc.width} * doc.height));
        for (std::size_t p = 0; p < ch.pixel_node.size(); ++p)
            if (ch.pixel_node[p] >= n) r.bad("pixel map entry " + std::to_string(p) + " names node " + std::to_string(ch.pixel_node[p]) + " of " + std::to_string(n));
    }
}

void check_removed(const Channel& ch, const Reader& r) {
    if (ch.removed.empty()) return;
    if (ch.removed.size() != ch.tree.size()) r.bad("removed flags do not match the node count");
    for (std::size_t i = 0; i < ch.removed.size(); ++i)
        if (ch.removed[i] > 1) r.bad("removed[" + std::to_string(i) + "] is not 0 or 1");
}

void check_skeletons(const Channel& ch, const Reader& r) {
    const Skeletons& s = ch.skeletons;
    if (s.branch_point_offset.empty()) r.bad("branch_point_offset is empty");
    const std::size_t branches = s.branch_point_offset.size() - 1;
    check_offsets(s.node_branch_offset, ch.tree.size() + 1, branches, "node_branch_offset", r);
    if (s.y.size() != s.x.size() || s.r.size() != s.x.size()) r.bad("x, y, r have different sizes");
    check_offsets(s.branch_point_offset, branches + 1, s.x.size(), "branch_point_offset", r);
    check_finite(s.x, "x", r);
    check_finite(s.y, "y", r);
    check_finite(s.r, "r", r);
}

void check_splines(const Channel& ch, const Reader& r) {
    const Splines& s = ch.splines;
    const std::size_t count = s.degree.size();
    check_offsets(s.node_spline_offset, ch.tree.size() + 1, count, "node_spline_offset", r);
    if (s.y.size() != s.x.size() || s.r.size() != s.x.size()) r.bad("x, y, r have different sizes");
    check_offsets(s.spline_cp_offset, count + 1, s.x.size(), "spline_cp_offset", r);
    for (std::size_t i = 0; i < count; ++i) {
        if (s.degree[i] > kMaxDegree) r.bad("spline " + std::to_string(i) + " has degree " + std::to_string(s.degree[i]) + " > 3");
        if (s.spline_cp_offset[i + 1] - s.spline_cp_offset[i] <= s.degree[i])
            r.bad("spline " + std::to_string(i) + " has too few control points for its degree");
    }
    check_finite(s.x, "x", r);
    check_finite(s.y, "y", r);
    check_finite(s.r, "r", r);
}

const char* kind_name(TreeKind k) { return k == TreeKind::Max ? "max" : "min"; }

}  // namespace

nlohmann::json container_meta_json(const Document& doc) {
    nlohmann::json channels = nlohmann::json::array();
    for (const Channel& ch : doc.channels)
        channels.push_back({{"name", ch.name}, {"kind", kind_name(ch.kind)}, {"connectivity", ch.connectivity}});
    return {{"width", doc.width},       {"height", doc.height},   {"bit_depth", doc.bit_depth},
            {"color_model", doc.color_model}, {"channels", channels}, {"packed", doc.packed},
            {"lossless", doc.lossless}, {"quant_step", doc.quant_step}, {"meta", doc.meta}};
}

namespace {

void check_document_header(const Document& doc, const Reader& r) {
    if (doc.bit_depth != 8 && doc.bit_depth != 16) r.bad("bit_depth must be 8 or 16");
    if (!std::isfinite(doc.quant_step) || doc.quant_step <= 0) r.bad("quant_step must be a positive number");
    if (doc.channels.size() > 255) r.bad("more than 255 channels");
    for (const Channel& ch : doc.channels) {
        if (ch.connectivity != 4 && ch.connectivity != 8) r.bad("connectivity must be 4 or 8");
        if (ch.kind != TreeKind::Max && ch.kind != TreeKind::Min) r.bad("tree kind must be max or min");
    }
}

// ---------------------------------------------------------------- chunk writing

void append_compressed_chunk(std::vector<std::uint8_t>& out, const char type[4], const std::vector<std::uint8_t>& raw, int level) {
    if (raw.size() >= 32) {
        std::vector<std::uint8_t> z(ZSTD_compressBound(raw.size()));
        const std::size_t n = ZSTD_compress(z.data(), z.size(), raw.data(), raw.size(), level);
        if (ZSTD_isError(n)) fail(kExitIo, std::string("zstd: ") + ZSTD_getErrorName(n));
        if (n < raw.size()) {
            z.resize(n);
            append_chunk(out, type, kFlagZstd, z, raw.size());
            return;
        }
    }
    append_chunk(out, type, 0, raw, raw.size());
}

// ---------------------------------------------------------------- chunk walking

struct RawChunk {
    ChunkInfo info;
    std::span<const std::uint8_t> stored;
};

// Verifies the header; returns it. `pos` is set to the first chunk.
ContainerInfo read_header(std::span<const std::uint8_t> bytes, const std::string& name) {
    const std::string ctx = name + ": header: ";
    if (bytes.size() < kHeaderSize) fail(kExitData, ctx + "file is too short to be a splinetree container (" + std::to_string(bytes.size()) + " bytes)");
    if (std::memcmp(bytes.data(), kSignature, 8) != 0) fail(kExitData, ctx + "bad signature (not a .spt file, or damaged in transfer)");
    const std::uint64_t sum = load_le<std::uint64_t>(bytes.data() + 20);
    if (XXH64(bytes.data(), 20, 0) != sum) fail(kExitData, ctx + "checksum mismatch");
    ContainerInfo info;
    info.major = load_le<std::uint16_t>(bytes.data() + 8);
    info.minor = load_le<std::uint16_t>(bytes.data() + 10);
    info.required_features = load_le<std::uint64_t>(bytes.data() + 12);
    if (info.major != kFormatMajor)
        fail(kExitData, ctx + "unsupported format version " + std::to_string(info.major) + "." + std::to_string(info.minor) +
                            " (this reader reads " + std::to_string(kFormatMajor) + ".x)");
    if (info.required_features & ~kKnownFeatures)
        fail(kExitData, ctx + "requires unknown features (bits 0x" + [&] {
            char b[32];
            std::snprintf(b, sizeof b, "%llx", static_cast<unsigned long long>(info.required_features & ~kKnownFeatures));
            return std::string(b);
        }() + ")");
    return info;
}

RawChunk next_chunk(std::span<const std::uint8_t> bytes, std::size_t pos, const std::string& name) {
    if (bytes.size() - pos < kChunkHeaderSize + kChunkTrailerSize)
        fail(kExitData, name + ": offset " + std::to_string(pos) + ": file ends inside a chunk header (truncated? missing END chunk)");
    const std::uint8_t* p = bytes.data() + pos;
    RawChunk c;
    c.info.type = printable_type(p);
    const std::string ctx = name + ": " + c.info.type + ": ";
    if (!valid_type(p)) fail(kExitData, ctx + "invalid chunk type at offset " + std::to_string(pos));
    c.info.offset = pos;
    c.info.critical = p[0] >= 'A' && p[0] <= 'Z';
    c.info.flags = load_le<std::uint32_t>(p + 4);
    c.info.stored_length = load_le<std::uint64_t>(p + 8);
    c.info.raw_length = load_le<std::uint64_t>(p + 16);
    const std::size_t avail = bytes.size() - pos - kChunkHeaderSize - kChunkTrailerSize;
    if (c.info.stored_length > avail) fail(kExitData, ctx + "stored length " + std::to_string(c.info.stored_length) + " exceeds the file (truncated?)");
    const std::size_t len = static_cast<std::size_t>(c.info.stored_length);
    const std::uint64_t sum = load_le<std::uint64_t>(p + kChunkHeaderSize + len);
    if (XXH64(p, kChunkHeaderSize + len, 0) != sum) fail(kExitData, ctx + "checksum mismatch (damaged data)");
    c.stored = bytes.subspan(pos + kChunkHeaderSize, len);
    return c;
}

bool known_type(const std::string& t) {
    return t == "META" || t == "TREE" || t == "ATTR" || t == "SKEL" || t == "SPLN" || t == "EDIT" || t == "END ";
}

std::vector<std::uint8_t> chunk_payload(const RawChunk& c, const std::string& ctx) {
    if (!(c.info.flags & kFlagZstd)) {
        if (c.info.raw_length != c.info.stored_length) fail(kExitData, ctx + "raw length differs from stored length of an uncompressed chunk");
        return {c.stored.begin(), c.stored.end()};
    }
    if (c.info.raw_length > kMaxRawLength) fail(kExitData, ctx + "raw length " + std::to_string(c.info.raw_length) + " exceeds the 4 GiB limit");
    const unsigned long long fs = ZSTD_getFrameContentSize(c.stored.data(), c.stored.size());
    if (fs == ZSTD_CONTENTSIZE_ERROR || fs == ZSTD_CONTENTSIZE_UNKNOWN || fs != c.info.raw_length)
        fail(kExitData, ctx + "zstd frame does not match the raw length");
    std::vector<std::uint8_t> raw;
    if (!detail::zstd_decompress_exact(c.stored, static_cast<std::size_t>(c.info.raw_length), raw))
        fail(kExitData, ctx + "zstd payload is damaged");
    return raw;
}

template <class F>
void walk(std::span<const std::uint8_t> bytes, const std::string& name, F&& on_chunk) {
    std::size_t pos = kHeaderSize;
    for (;;) {
        RawChunk c = next_chunk(bytes, pos, name);
        pos += kChunkHeaderSize + c.stored.size() + kChunkTrailerSize;
        c.info.known = known_type(c.info.type);
        const bool end = c.info.type == "END ";
        on_chunk(c);
        if (end) {
            if (pos != bytes.size()) fail(kExitData, name + ": END : " + std::to_string(bytes.size() - pos) + " bytes after the END chunk");
            return;
        }
    }
}

std::uint32_t check_channel_index(Reader& r, const Document& doc, const std::vector<bool>& have_tree, bool need_tree) {
    const std::uint32_t ci = r.get<std::uint32_t>();
    if (ci >= doc.channels.size()) r.bad("channel index " + std::to_string(ci) + " out of range (" + std::to_string(doc.channels.size()) + " channels)");
    if (need_tree && !have_tree[ci]) r.bad("channel " + std::to_string(ci) + " has no TREE chunk before this one");
    return ci;
}

}  // namespace

// ---------------------------------------------------------------- public: low level

std::vector<std::uint8_t> make_header(std::uint16_t major, std::uint16_t minor, std::uint64_t features) {
    std::vector<std::uint8_t> h(kHeaderSize);
    std::memcpy(h.data(), kSignature, 8);
    store_le(h.data() + 8, major);
    store_le(h.data() + 10, minor);
    store_le(h.data() + 12, features);
    store_le(h.data() + 20, static_cast<std::uint64_t>(XXH64(h.data(), 20, 0)));
    return h;
}

void append_chunk(std::vector<std::uint8_t>& out, const char type[4], std::uint32_t flags,
                  std::span<const std::uint8_t> stored, std::uint64_t raw_length) {
    const std::size_t start = out.size();
    out.resize(start + kChunkHeaderSize);
    std::memcpy(out.data() + start, type, 4);
    store_le(out.data() + start + 4, flags);
    store_le(out.data() + start + 8, static_cast<std::uint64_t>(stored.size()));
    store_le(out.data() + start + 16, raw_length);
    out.insert(out.end(), stored.begin(), stored.end());
    const std::uint64_t sum = XXH64(out.data() + start, out.size() - start, 0);
    out.resize(out.size() + 8);
    store_le(out.data() + out.size() - 8, sum);
}

ContainerInfo list_chunks(std::span<const std::uint8_t> bytes, const std::string& name) {
    ContainerInfo info = read_header(bytes, name);
    walk(bytes, name, [&](const RawChunk& c) { info.chunks.push_back(c.info); });
    return info;
}

// ---------------------------------------------------------------- serialize

std::vector<std::uint8_t> serialize(const Document& doc, int threads) {
    Reader check;  // only used for its error prefix
    check.ctx = "serialize: META";
    check_document_header(doc, check);
    const bool shared_splines =
        doc.packed && std::any_of(doc.channels.begin(), doc.channels.end(), [](const Channel& c) { return c.has_splines; });
    std::vector<std::uint8_t> out = make_header(kFormatMajor, kFormatMinor, shared_splines ? kFeatureSharedSplines : 0);
    const int level = doc.packed ? kChunkZstdLevelPacked : kChunkZstdLevelWork;

    const std::string meta = container_meta_json(doc).dump();
    append_compressed_chunk(out, "META", std::vector<std::uint8_t>(meta.begin(), meta.end()), level);

    for (std::size_t ci = 0; ci < doc.channels.size(); ++ci) {
        const Channel& ch = doc.channels[ci];
        const NodeArrays& t = ch.tree;
        const std::string pre = "serialize: channel " + std::to_string(ci) + ": ";
        check.ctx = pre + "TREE";
        check_tree(doc, ch, check);
        const bool pixel_map = !ch.pixel_node.empty();
        {
            Writer w;
            w.put(static_cast<std::uint32_t>(ci));
            w.put(static_cast<std::uint32_t>(t.size()));
            w.put(static_cast<std::uint8_t>(pixel_map ? kTreeHasPixelMap : 0));
            w.put_array(t.parent);
            w.put_array(t.level);
            w.put_array(t.area);
            w.put_array(t.x0);
            w.put_array(t.y0);
            w.put_array(t.x1);
            w.put_array(t.y1);
            w.put_array(t.perimeter);
            w.put_array(t.depth);
            if (pixel_map) w.put_array(ch.pixel_node);
            append_compressed_chunk(out, "TREE", w.out, level);
        }
        if (!ch.removed.empty()) {
            check.ctx = pre + "ATTR";
            check_removed(ch, check);
            Writer w;
            w.put(static_cast<std::uint32_t>(ci));
            w.put(static_cast<std::uint32_t>(t.size()));
            w.put_array(ch.removed);
            append_compressed_chunk(out, "ATTR", w.out, level);
        }
        if (ch.has_skeletons) {
            check.ctx = pre + "SKEL";
            check_skeletons(ch, check);
            const Skeletons& s = ch.skeletons;
            Writer w;
            w.put(static_cast<std::uint32_t>(ci));
            w.put(static_cast<std::uint32_t>(t.size()));
            w.put(static_cast<std::uint32_t>(s.branch_point_offset.size() - 1));
            w.put(static_cast<std::uint32_t>(s.x.size()));
            w.put_array(s.node_branch_offset);
            w.put_array(s.branch_point_offset);
            w.put_array(s.x);
            w.put_array(s.y);
            w.put_array(s.r);
            append_compressed_chunk(out, "SKEL", w.out, level);
        }
        if (ch.has_splines) {
            check.ctx = pre + "SPLN";
            check_splines(ch, check);
            const Splines& s = ch.splines;
            Writer w;
            w.put(static_cast<std::uint32_t>(ci));
            w.put(static_cast<std::uint32_t>(t.size()));
            w.put(static_cast<std::uint32_t>(s.degree.size()));
            w.put(static_cast<std::uint32_t>(s.x.size()));
            w.put(doc.packed ? kSplineFormShared : kSplineFormFloat);
            w.put_array(s.node_spline_offset);
            if (!doc.packed) {
                w.put_array(s.degree);
                w.put_array(s.spline_cp_offset);
                w.put_array(s.x);
                w.put_array(s.y);
                w.put_array(s.r);
            } else {
                std::vector<std::int32_t> q(s.x.size() * 3);
                const float* src[3] = {s.x.data(), s.y.data(), s.r.data()};
                for (std::size_t i = 0; i < s.x.size(); ++i)
                    for (int c = 0; c < 3; ++c) {
                        const double v = std::nearbyint(static_cast<double>(src[c][i]) / doc.quant_step);
                        if (!(std::fabs(v) <= kCpMaxAbs)) check.bad("control point " + std::to_string(i) + " is outside the quantization range");
                        q[3 * i + c] = static_cast<std::int32_t>(v);
                    }
                // Form 2: a reference per spline, then degree and control-point count of the
                // stored ones, then their control points (SPEC.md 5.5).
                const std::vector<std::uint32_t> source = detail::shared_spline_sources(t.parent, s, q);
                for (const std::uint32_t v : source) w.put_varint(v);
                std::vector<std::int32_t> stored;
                stored.reserve(q.size());
                for (std::size_t i = 0; i < source.size(); ++i)
                    if (source[i] == 0) w.put(s.degree[i]);
                for (std::size_t i = 0; i < source.size(); ++i)
                    if (source[i] == 0) {
                        w.put_varint(s.spline_cp_offset[i + 1] - s.spline_cp_offset[i]);
                        stored.insert(stored.end(), q.begin() + 3 * std::ptrdiff_t(s.spline_cp_offset[i]),
                                      q.begin() + 3 * std::ptrdiff_t(s.spline_cp_offset[i + 1]));
                    }
                const CpEncoded enc = encode_cp_best(stored, threads);
                w.put(static_cast<std::uint8_t>(enc.coder));
                w.put(static_cast<std::uint64_t>(enc.bytes.size()));
                w.put_bytes(enc.bytes);
            }
            append_compressed_chunk(out, "SPLN", w.out, level);
        }
    }
    if (!doc.edits.empty()) {
        Writer w;
        w.put(static_cast<std::uint32_t>(doc.edits.size()));
        for (const std::string& e : doc.edits) {
            w.put(static_cast<std::uint64_t>(e.size()));
            w.put_bytes({reinterpret_cast<const std::uint8_t*>(e.data()), e.size()});
        }
        append_compressed_chunk(out, "EDIT", w.out, level);
    }
    append_chunk(out, "END ", 0, {}, 0);
    return out;
}

// ---------------------------------------------------------------- deserialize

namespace {

template <class T>
T json_get(const nlohmann::json& j, const char* key, const Reader& r) {
    const auto it = j.find(key);
    if (it == j.end()) r.bad(std::string("missing \"") + key + "\"");
    try {
        if constexpr (std::is_same_v<T, std::string>) {
            if (!it->is_string()) r.bad(std::string("\"") + key + "\" is not a string");
        } else if constexpr (std::is_same_v<T, bool>) {
            if (!it->is_boolean()) r.bad(std::string("\"") + key + "\" is not a boolean");
        } else if constexpr (std::is_integral_v<T>) {
            if (!it->is_number_unsigned()) r.bad(std::string("\"") + key + "\" is not a non-negative integer");
            const auto v = it->get<std::uint64_t>();
            if (v > std::numeric_limits<T>::max()) r.bad(std::string("\"") + key + "\" is out of range");
            return static_cast<T>(v);
        } else {
            if (!it->is_number()) r.bad(std::string("\"") + key + "\" is not a number");
        }
        return it->get<T>();
    } catch (const nlohmann::json::exception& e) {
        r.bad(std::string("\"") + key + "\": " + e.what());
    }
}

void parse_meta(Document& doc, std::span<const std::uint8_t> payload, Reader& r) {
    nlohmann::json j;
    try {
        j = parse_json(payload.begin(), payload.end());
    } catch (const std::exception& e) {
        r.bad("not valid JSON: " + json_error_text(e));
    }
    if (!j.is_object()) r.bad("not a JSON object");
    doc.width = json_get<std::uint32_t>(j, "width", r);
    doc.height = json_get<std::uint32_t>(j, "height", r);
    // Every container comes from an image the tree stage takes (under 2^28 pixels with its
    // border): larger sizes are damage, refused before a reader allocates an image of them.
    if (doc.width > kMaxImagePixels || doc.height > kMaxImagePixels ||
        std::uint64_t{doc.width} * doc.height > kMaxImagePixels)
        r.bad("image size " + std::to_string(doc.width) + "x" + std::to_string(doc.height) + " exceeds 2^28 pixels");
    doc.bit_depth = json_get<std::uint8_t>(j, "bit_depth", r);
    doc.color_model = json_get<std::string>(j, "color_model", r);
    doc.packed = json_get<bool>(j, "packed", r);
    doc.lossless = json_get<bool>(j, "lossless", r);
    doc.quant_step = json_get<double>(j, "quant_step", r);
    const auto m = j.find("meta");
    if (m != j.end() && !m->is_object()) r.bad("\"meta\" is not an object");
    doc.meta = m == j.end() ? nlohmann::json::object() : *m;
    // The members the tools read or extend: "stages" and "input" are objects, and the float
    // range that maps a float image back is [lo, hi] with finite lo < hi.
    for (const char* key : {"stages", "input"}) {
        const auto v = doc.meta.find(key);
        if (v != doc.meta.end() && !v->is_object()) r.bad(std::string("meta.") + key + " is not an object");
    }
    if (const auto in = doc.meta.find("input"); in != doc.meta.end()) {
        if (const auto fr = in->find("float_range"); fr != in->end()) {
            const bool numbers = fr->is_array() && fr->size() == 2 && (*fr)[0].is_number() && (*fr)[1].is_number();
            const double lo = numbers ? (*fr)[0].get<double>() : 0, hi = numbers ? (*fr)[1].get<double>() : 0;
            if (!(numbers && std::isfinite(lo) && std::isfinite(hi) && lo < hi))
                r.bad("meta.input.float_range is not [lo, hi] with finite lo < hi");
        }
    }
    const auto chs = j.find("channels");
    if (chs == j.end() || !chs->is_array()) r.bad("\"channels\" is missing or not an array");
    if (chs->size() > 255) r.bad("more than 255 channels");
    for (const auto& c : *chs) {
        if (!c.is_object()) r.bad("a channel entry is not an object");
        Channel ch;
        ch.name = json_get<std::string>(c, "name", r);
        // Names go into one-line messages and file names.
        if (std::any_of(ch.name.begin(), ch.name.end(), [](char x) { return static_cast<unsigned char>(x) < 0x20 || x == 0x7f; }))
            r.bad("a channel name holds control characters");
        const std::string kind = json_get<std::string>(c, "kind", r);
        if (kind == "max") ch.kind = TreeKind::Max;
        else if (kind == "min") ch.kind = TreeKind::Min;
        else r.bad("channel kind \"" + kind + "\" is not max or min");
        ch.connectivity = json_get<std::uint8_t>(c, "connectivity", r);
        doc.channels.push_back(std::move(ch));
    }
    check_document_header(doc, r);
}

}  // namespace

namespace {

// Form 2's spline table (SPEC.md 5.5): per spline a reference (0: stored, 1 + j: spline j of the
// node's parent), then the degree and control-point count of each stored spline. Fills the
// channel's degree and spline_cp_offset (a reference takes its source's) and `source`.
void read_spline_sources(Channel& ch, std::uint32_t count, Reader& r, std::vector<std::uint32_t>& source) {
    Splines& s = ch.splines;
    const std::size_t n = ch.tree.size();
    check_offsets(s.node_spline_offset, n + 1, count, "node_spline_offset", r);
    if (count > r.remaining()) r.bad("spline count exceeds the payload");
    source.resize(count);
    std::size_t stored = 0;
    for (std::uint32_t& v : source) {
        v = r.get_varint32("spline reference");
        stored += v == 0;
    }
    const std::vector<std::uint8_t> degree = r.get_array<std::uint8_t>(stored);
    s.degree.resize(count);
    s.spline_cp_offset.assign(std::size_t{count} + 1, 0);
    std::size_t next = 0;
    std::uint64_t total = 0;
    for (std::size_t node = 0; node < n; ++node) {
        const std::uint32_t parent = ch.tree.parent[node];
        const std::uint32_t first = s.node_spline_offset[parent], held = s.node_spline_offset[parent + 1] - first;
        for (std::uint32_t i = s.node_spline_offset[node]; i < s.node_spline_offset[node + 1]; ++i) {
            std::uint32_t m = 0;
            if (source[i] == 0) {
                s.degree[i] = degree[next++];
                m = r.get_varint32("control-point count");
            } else {
                if (node == 0) r.bad("spline " + std::to_string(i) + " of the root refers to a parent spline");
                if (source[i] > held)
                    r.bad("spline " + std::to_string(i) + " refers to spline " + std::to_string(source[i] - 1) + " of node " +
                          std::to_string(parent) + ", which has " + std::to_string(held));
                const std::uint32_t j = first + source[i] - 1;  // before i: parents come first
                s.degree[i] = s.degree[j];
                m = s.spline_cp_offset[j + 1] - s.spline_cp_offset[j];
            }
            total += m;
            if (total > std::numeric_limits<std::uint32_t>::max()) r.bad("more than 2^32 - 1 control points");
            s.spline_cp_offset[i + 1] = static_cast<std::uint32_t>(total);
        }
    }
}

// The control points of a packed SPLN (form 1, or form 2 with `source` from
// read_spline_sources): the coded triples of the stored splines, then each reference's copy of
// its parent's spline.
void read_packed_points(Channel& ch, double quant_step, std::uint8_t form, std::uint32_t cps,
                        const std::vector<std::uint32_t>& source, Reader& r) {
    Splines& s = ch.splines;
    const std::size_t count = s.degree.size(), n = ch.tree.size();
    const bool shared = form == kSplineFormShared;
    if (shared && s.spline_cp_offset.back() != cps)
        r.bad("the splines hold " + std::to_string(s.spline_cp_offset.back()) + " control points, the chunk says " +
              std::to_string(cps));
    std::uint64_t stored = cps;
    if (shared) {
        stored = 0;
        for (std::size_t i = 0; i < count; ++i)
            if (source[i] == 0) stored += s.spline_cp_offset[i + 1] - s.spline_cp_offset[i];
    }
    const std::uint8_t coder = r.get<std::uint8_t>();
    if (coder > static_cast<std::uint8_t>(CpCoder::DracoQuantized)) r.bad("unknown control-point coder " + std::to_string(coder));
    const std::uint64_t len = r.get<std::uint64_t>();
    const auto coded = r.get_bytes(len);
    // At least one byte of coded data per three triples: bounds the decode allocation.
    if (stored > 0 && coded.empty()) r.bad("no coded control points");
    if (stored > std::uint64_t{coded.size()} * 4096) r.bad("control-point count is implausible for the coded size");
    std::vector<std::int32_t> q;
    try {
        q = decode_cp(static_cast<CpCoder>(coder), coded, static_cast<std::size_t>(stored));
    } catch (const Error& e) {
        r.bad(e.what());
    }
    s.x.resize(cps);
    s.y.resize(cps);
    s.r.resize(cps);
    const auto put = [&](std::size_t to, std::size_t from) {
        s.x[to] = static_cast<float>(q[3 * from] * quant_step);
        s.y[to] = static_cast<float>(q[3 * from + 1] * quant_step);
        s.r[to] = static_cast<float>(q[3 * from + 2] * quant_step);
    };
    if (!shared) {
        for (std::size_t i = 0; i < cps; ++i) put(i, i);
        return;
    }
    std::size_t next = 0;  // the next stored triple
    for (std::size_t node = 0; node < n; ++node)
        for (std::uint32_t i = s.node_spline_offset[node]; i < s.node_spline_offset[node + 1]; ++i) {
            const std::uint32_t at = s.spline_cp_offset[i], m = s.spline_cp_offset[i + 1] - at;
            if (source[i] == 0) {
                for (std::uint32_t k = 0; k < m; ++k) put(at + k, next++);
            } else {  // the parent's spline, already in place (parents come first)
                const std::uint32_t from = s.spline_cp_offset[s.node_spline_offset[ch.tree.parent[node]] + source[i] - 1];
                std::copy_n(s.x.begin() + from, m, s.x.begin() + at);
                std::copy_n(s.y.begin() + from, m, s.y.begin() + at);
                std::copy_n(s.r.begin() + from, m, s.r.begin() + at);
            }
        }
}

}  // namespace

Document deserialize(std::span<const std::uint8_t> bytes, const std::string& name) {
    const std::uint64_t features = read_header(bytes, name).required_features;
    Document doc;
    bool have_meta = false, have_edit = false;
    std::vector<bool> have_tree, have_attr;
    std::size_t index = 0;
    walk(bytes, name, [&](const RawChunk& c) {
        const std::string& type = c.info.type;
        const std::string ctx = name + ": " + type + ": ";
        Reader r;
        r.ctx = name + ": " + type;
        if (index++ == 0 && type != "META") r.bad("the first chunk must be META");
        if (!c.info.known) {
            if (c.info.critical) r.bad("unknown critical chunk (written by a newer version?)");
            return;  // unknown ancillary: skipped
        }
        if (c.info.flags & ~kKnownFlags) r.bad("unknown chunk flags 0x" + std::to_string(c.info.flags));
        if (type == "END ") {
            if (c.info.stored_length != 0 || c.info.raw_length != 0) r.bad("END chunk is not empty");
            if (c.info.flags != 0) r.bad("END chunk has flags");
            return;
        }
        const std::vector<std::uint8_t> payload = chunk_payload(c, ctx);
        r.data = payload;
        if (type == "META") {
            if (have_meta) r.bad("more than one META chunk");
            have_meta = true;
            parse_meta(doc, payload, r);
            have_tree.assign(doc.channels.size(), false);
            have_attr.assign(doc.channels.size(), false);
            return;
        }
        if (type == "EDIT") {
            if (have_edit) r.bad("more than one EDIT chunk");
            have_edit = true;
            const std::uint32_t count = r.get<std::uint32_t>();
            if (count > r.remaining() / 8) r.bad("edit count exceeds the payload");
            doc.edits.reserve(count);
            for (std::uint32_t i = 0; i < count; ++i) {
                const std::uint64_t len = r.get<std::uint64_t>();
                const auto s = r.get_bytes(len);
                doc.edits.emplace_back(s.begin(), s.end());
            }
            r.expect_end();
            return;
        }
        if (type == "TREE") {
            const std::uint32_t ci = check_channel_index(r, doc, have_tree, false);
            if (have_tree[ci]) r.bad("more than one TREE chunk for channel " + std::to_string(ci));
            have_tree[ci] = true;
            Channel& ch = doc.channels[ci];
            NodeArrays& t = ch.tree;
            const std::uint32_t n = r.get<std::uint32_t>();
            const std::uint8_t flags = r.get<std::uint8_t>();
            if (flags & ~kTreeHasPixelMap) r.bad("unknown TREE flags");
            t.parent = r.get_array<std::uint32_t>(n);
            t.level = r.get_array<std::uint16_t>(n);
            t.area = r.get_array<std::uint64_t>(n);
            t.x0 = r.get_array<std::uint32_t>(n);
            t.y0 = r.get_array<std::uint32_t>(n);
            t.x1 = r.get_array<std::uint32_t>(n);
            t.y1 = r.get_array<std::uint32_t>(n);
            t.perimeter = r.get_array<std::uint64_t>(n);
            t.depth = r.get_array<std::uint32_t>(n);
            if (flags & kTreeHasPixelMap) {
                const std::uint64_t pixels = std::uint64_t{doc.width} * doc.height;
                if (pixels == 0) r.bad("pixel map present for an empty image");
                ch.pixel_node = r.get_array<std::uint32_t>(pixels);
            }
            r.expect_end();
            check_tree(doc, ch, r);
            build_children(t);
            return;
        }
        // Per-channel chunks that follow the TREE.
        const std::uint32_t ci = check_channel_index(r, doc, have_tree, true);
        Channel& ch = doc.channels[ci];
        const std::uint32_t n = r.get<std::uint32_t>();
        if (n != ch.tree.size()) r.bad("node count " + std::to_string(n) + " differs from the TREE's " + std::to_string(ch.tree.size()));
        if (type == "ATTR") {
            if (have_attr[ci]) r.bad("more than one ATTR chunk for channel " + std::to_string(ci));
            have_attr[ci] = true;
            ch.removed = r.get_array<std::uint8_t>(n);
            r.expect_end();
            check_removed(ch, r);
            if (ch.removed.empty()) r.bad("empty removed flags");
        } else if (type == "SKEL") {
            if (ch.has_skeletons) r.bad("more than one SKEL chunk for channel " + std::to_string(ci));
            ch.has_skeletons = true;
            Skeletons& s = ch.skeletons;
            const std::uint32_t branches = r.get<std::uint32_t>();
            const std::uint32_t points = r.get<std::uint32_t>();
            s.node_branch_offset = r.get_array<std::uint32_t>(std::uint64_t{n} + 1);
            s.branch_point_offset = r.get_array<std::uint32_t>(std::uint64_t{branches} + 1);
            s.x = r.get_array<float>(points);
            s.y = r.get_array<float>(points);
            s.r = r.get_array<float>(points);
            r.expect_end();
            check_skeletons(ch, r);
        } else if (type == "SPLN") {
            if (ch.has_splines) r.bad("more than one SPLN chunk for channel " + std::to_string(ci));
            ch.has_splines = true;
            Splines& s = ch.splines;
            const std::uint32_t count = r.get<std::uint32_t>();
            const std::uint32_t cps = r.get<std::uint32_t>();
            const std::uint8_t form = r.get<std::uint8_t>();
            const bool packed_form = form == kSplineFormPacked || form == kSplineFormShared;
            if (form > kSplineFormShared || packed_form != doc.packed)
                r.bad("control-point form " + std::to_string(form) + " does not match META packed=" + (doc.packed ? "true" : "false"));
            if (form == kSplineFormShared && !(features & kFeatureSharedSplines))
                r.bad("control-point form 2 in a file without required feature bit 0");
            // Packed control points per byte of the chunk as stored: references and a compressed
            // payload must not turn a few hundred bytes into gigabytes of control points.
            if (packed_form && std::uint64_t{cps} > std::uint64_t{c.stored.size()} * kMaxPointsPerStoredByte)
                r.bad("control-point count " + std::to_string(cps) + " is implausible for a chunk of " +
                      std::to_string(c.stored.size()) + " bytes");
            s.node_spline_offset = r.get_array<std::uint32_t>(std::uint64_t{n} + 1);
            std::vector<std::uint32_t> source;  // form 2: per spline, 0 (stored) or 1 + index in the parent
            if (form == kSplineFormShared) {
                read_spline_sources(ch, count, r, source);
            } else {
                s.degree = r.get_array<std::uint8_t>(count);
                s.spline_cp_offset = r.get_array<std::uint32_t>(std::uint64_t{count} + 1);
            }
            if (form == kSplineFormFloat) {
                s.x = r.get_array<float>(cps);
                s.y = r.get_array<float>(cps);
                s.r = r.get_array<float>(cps);
            } else {
                read_packed_points(ch, doc.quant_step, form, cps, source, r);
            }
            r.expect_end();
            check_splines(ch, r);
        }
    });
    if (!have_meta) fail(kExitData, name + ": META: missing");
    for (std::size_t ci = 0; ci < doc.channels.size(); ++ci)
        if (!have_tree[ci]) fail(kExitData, name + ": TREE: missing for channel " + std::to_string(ci));
    return doc;
}

// ---------------------------------------------------------------- files

namespace {

// The whole file or stdin; `container`: stop as soon as the first bytes are not a container's
// signature, so that an endless stream (`yes |`, /dev/zero) fails at once instead of filling memory.
std::vector<std::uint8_t> read_all(const std::string& path, bool container) {
    const bool is_stdin = path == "-";
    const std::string shown = is_stdin ? "<stdin>" : path;
    int fd = 0;
    if (!is_stdin) {
        fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
        if (fd < 0) fail(kExitNoInput, path + ": cannot open: " + std::strerror(errno));
        struct stat st{};
        if (::fstat(fd, &st) == 0 && S_ISDIR(st.st_mode)) {
            ::close(fd);
            fail(kExitNoInput, path + ": is a directory");
        }
    }
    std::vector<std::uint8_t> data;
    std::uint8_t buf[1 << 16];
    for (;;) {
        const ssize_t n = ::read(fd, buf, sizeof buf);
        if (n < 0) {
            if (errno == EINTR) continue;
            const int err = errno;
            if (!is_stdin) ::close(fd);
            fail(kExitIo, shown + ": read error: " + std::strerror(err));
        }
        if (n == 0) break;
        const bool signature_checked = data.size() >= sizeof kSignature;
        data.insert(data.end(), buf, buf + n);
        if (container && !signature_checked && data.size() >= sizeof kSignature &&
            std::memcmp(data.data(), kSignature, sizeof kSignature) != 0) {
            if (!is_stdin) ::close(fd);
            fail(kExitData, shown + ": header: bad signature (not a .spt file, or damaged in transfer)");
        }
    }
    if (!is_stdin) ::close(fd);
    return data;
}

}  // namespace

std::vector<std::uint8_t> read_file_bytes(const std::string& path) { return read_all(path, false); }
std::vector<std::uint8_t> read_container_bytes(const std::string& path) {
    note_input(path);
    return read_all(path, true);
}


void snap_control_points(Document& doc) {
    if (!doc.packed || !(doc.quant_step > 0)) return;
    for (Channel& ch : doc.channels)
        for (std::vector<float>* values : {&ch.splines.x, &ch.splines.y, &ch.splines.r})
            for (float& v : *values) {
                const double q = std::nearbyint(static_cast<double>(v) / doc.quant_step);  // as serialize codes it
                if (std::fabs(q) <= kCpMaxAbs) v = static_cast<float>(static_cast<std::int32_t>(q) * doc.quant_step);  // as deserialize
            }
}

StagedFile stage_file(const std::string& path, std::span<const std::uint8_t> bytes) {
    if (path == "-") fail(kExitUsage, "cannot stage stdout: give a file path");
    namespace fs = std::filesystem;
    if (fs::path(path).filename().empty()) fail(kExitCantCreate, path + ": not a file name");
    const OutputPlace place = output_place(path);
    const fs::path& target = place.target;
    const fs::path& dir = place.temp_folder;
    const fs::path tmp = dir / temp_file_name(target.filename().string(), ".tmp" + unique_temp_suffix());
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (fd < 0) fail(kExitCantCreate, path + ": cannot create " + tmp.string() + ": " + std::strerror(errno));
    auto abandon = [&](int code, const std::string& what) {
        const int err = errno;
        ::close(fd);
        ::unlink(tmp.c_str());
        fail(code, path + ": " + what + ": " + std::strerror(err));
    };
    // The rename makes a write atomic for readers and against a failing process; the fsyncs of
    // the file and its folder add durability against power loss. SPLINETREE_FSYNC=0 skips them
    // (scratch outputs, slow virtual disks).
    const bool durable = durable_writes();
    if (!write_all(fd, bytes.data(), bytes.size())) abandon(kExitIo, "write error");
    if (durable && ::fsync(fd) != 0) abandon(kExitIo, "fsync failed");
    if (::close(fd) != 0) {
        const int err = errno;
        ::unlink(tmp.c_str());
        fail(kExitIo, path + ": close failed: " + std::strerror(err));
    }
    return StagedFile{tmp.string(), target.string(), durable && !place.through ? dir.string() : std::string(),
                      place.through};
}

void write_file_atomic(const std::string& path, std::span<const std::uint8_t> bytes) {
    if (path == "-") {
        if (::isatty(STDOUT_FILENO)) fail(kExitUsage, "refusing to write binary data to a terminal (redirect stdout or give an output file)");
        if (!write_all(STDOUT_FILENO, bytes.data(), bytes.size())) fail(kExitIo, std::string("<stdout>: write error: ") + std::strerror(errno));
        return;
    }
    commit_staged(stage_file(path, bytes));
}

Document read_container(const std::string& path) {
    return naming_file(path, [&] { return deserialize(read_container_bytes(path), shown_path(path)); });
}

void write_container(const Document& doc, const std::string& path, int threads) {
    write_file_atomic(path, serialize(doc, threads));
}

}  // namespace spt
