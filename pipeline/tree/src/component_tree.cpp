#include "spt/component_tree.hpp"

#include <sys/mman.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <new>
#include <utility>

#include "spt/errors.hpp"

namespace spt {
namespace {

constexpr unsigned kNeighbourShift = 28;  // queue entries: pixel | next-neighbour index << 28
constexpr std::uint32_t kPixelMask = (1u << kNeighbourShift) - 1;

// Asks for transparent huge pages over the 2 MiB-aligned part of [p, p + bytes): a page fault
// then maps 2 MiB at once. Only for arrays that get written in full.
inline void hint_huge_pages(const void* p, std::size_t bytes) {
    constexpr std::uintptr_t kHuge = std::uintptr_t(1) << 21;
    const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
    const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(p) + bytes) & ~(kHuge - 1);
    if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

// Maps the pages of [p, p + bytes) writable at once (one call instead of a page fault per 4 KiB
// page where huge pages are not available). Only for memory about to be written in full; a
// kernel without MADV_POPULATE_WRITE (before 5.14) just faults the pages in as before.
inline void prefault(const void* p, std::size_t bytes) {
#ifdef MADV_POPULATE_WRITE
    constexpr std::uintptr_t kPage = 4096;
    const std::uintptr_t begin = reinterpret_cast<std::uintptr_t>(p) & ~(kPage - 1);
    const std::uintptr_t end = reinterpret_cast<std::uintptr_t>(p) + bytes;
    if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_POPULATE_WRITE);
#else
    (void)p;
    (void)bytes;
#endif
}

// Reserves a vector's storage with huge pages hinted and mapped (before anything is written;
// the vector is then filled to n).
template <class T>
void reserve_huge(std::vector<T>& v, std::size_t n) {
    v.reserve(n);
    hint_huge_pages(v.data(), n * sizeof(T));
    prefault(v.data(), n * sizeof(T));
}

// Uninitialized scratch array. Large ones are mapped directly, so that only the pages actually
// written cost memory and release gives them back to the system at once (a heap block may
// stay resident after free). Not reserved against overcommit: the node arrays are sized for
// the worst case (a node per pixel) and only their used part is ever written.
template <class T>
class Buffer {
public:
    Buffer() = default;
    // `huge`: 2 MiB-aligned with huge pages hinted (fewer page faults; written pages are
    // resident in 2 MiB steps).
    // `full`: the whole array gets written, so its pages are mapped at once (prefault).
    explicit Buffer(std::size_t n, bool huge = false, bool full = false) {
        bytes_ = std::max<std::size_t>(n, 1) * sizeof(T);
        if (bytes_ >= (std::size_t(1) << 20)) {
            constexpr std::size_t kHuge = std::size_t(1) << 21;
            if (huge) bytes_ += kHuge;
            void* p = mmap(nullptr, bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
            if (p == MAP_FAILED) throw std::bad_alloc();
            base_ = p;
            mapped_ = true;
            if (huge) {
                const std::uintptr_t at = (reinterpret_cast<std::uintptr_t>(p) + kHuge - 1) & ~std::uintptr_t(kHuge - 1);
                p = reinterpret_cast<void*>(at);
                hint_huge_pages(p, bytes_ - kHuge);
            }
            data_ = static_cast<T*>(p);
            if (full) prefault(data_, n * sizeof(T));
        } else {
            base_ = ::operator new(bytes_);
            data_ = static_cast<T*>(base_);
        }
    }
    Buffer(Buffer&& other) noexcept { swap(other); }
    Buffer& operator=(Buffer&& other) noexcept {
        Buffer(std::move(other)).swap(*this);
        return *this;
    }
    Buffer(const Buffer&) = delete;
    Buffer& operator=(const Buffer&) = delete;
    ~Buffer() { release(); }

    void release() {
        if (data_ == nullptr) return;
        if (mapped_)
            munmap(base_, bytes_);
        else
            ::operator delete(base_);
        data_ = nullptr;
        base_ = nullptr;
        bytes_ = 0;
        mapped_ = false;
    }
    T* data() const { return data_; }
    T& operator[](std::size_t i) const { return data_[i]; }

private:
    void swap(Buffer& other) noexcept {
        std::swap(data_, other.data_);
        std::swap(base_, other.base_);
        std::swap(bytes_, other.bytes_);
        std::swap(mapped_, other.mapped_);
    }
    T* data_ = nullptr;
    void* base_ = nullptr;
    std::size_t bytes_ = 0;
    bool mapped_ = false;
};

// Stacks of pending boundary pixels per key, with a two-level bitmap to find the lowest
// non-empty key fast for 8- and 16-bit keys alike. Each stack is a chain of fixed-size chunks
// from one pool, recycled through a free list: memory follows the queue's largest size (the
// flooding front), not the image, and recycled chunks are still in cache. (A pixel is in the
// queue at most once at a time, so `total` pixels bound the chunks ever needed.)
class BoundaryQueue {
public:
    BoundaryQueue(int max_key, std::size_t total)
        : top_(std::size_t(max_key) + 1, kNone), fill_(std::size_t(max_key) + 1, 0),
          entries_((total / kChunk + std::size_t(max_key) + 1) * kChunk),
          below_(total / kChunk + std::size_t(max_key) + 1),
          words_((std::size_t(max_key) + 64) / 64, 0), summary_((words_.size() + 63) / 64, 0) {
        free_.reserve(below_.size());
    }

    void push(std::uint16_t key, std::uint32_t entry) {
        std::uint32_t& top = top_[key];
        std::uint32_t& fill = fill_[key];
        if (top == kNone || fill == kChunk) {
            if (top == kNone) {
                words_[key >> 6] |= 1ull << (key & 63);
                summary_[key >> 12] |= 1ull << ((key >> 6) & 63);
            }
            std::uint32_t chunk = fresh_;
            if (free_.empty()) {
                ++fresh_;
            } else {
                chunk = free_.back();
                free_.pop_back();
            }
            below_[chunk] = top;
            top = chunk;
            fill = 0;
        }
        entries_[std::size_t(top) * kChunk + fill++] = entry;
    }
    // Pops an entry of the lowest key into `entry`; false when the queue is empty (no key bit
    // set: no element counter to keep). `following`: the entry below it in its stack, likely the
    // one popped next (to prefetch its pixel), or the popped one.
    bool pop_lowest(std::uint32_t& entry, std::uint32_t& following) {
        std::size_t s = 0;
        while (s < summary_.size() && summary_[s] == 0) ++s;
        if (s == summary_.size()) return false;
        const std::size_t word = s * 64 + std::size_t(__builtin_ctzll(summary_[s]));
        const std::size_t key = word * 64 + std::size_t(__builtin_ctzll(words_[word]));
        const std::uint32_t top = top_[key];
        const std::uint32_t fill = --fill_[key];
        entry = entries_[std::size_t(top) * kChunk + fill];
        following = entry;
        if (fill != 0) {
            following = entries_[std::size_t(top) * kChunk + fill - 1];
        } else {
            free_.push_back(top);
            const std::uint32_t below = below_[top];
            top_[key] = below;
            if (below != kNone) {
                fill_[key] = kChunk;
                following = entries_[std::size_t(below) * kChunk + kChunk - 1];
            } else {
                words_[word] &= ~(1ull << (key & 63));
                if (words_[word] == 0) summary_[s] &= ~(1ull << (word & 63));
            }
        }
        return true;
    }

private:
    static constexpr std::uint32_t kChunk = 128;
    static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
    std::vector<std::uint32_t> top_, fill_;  // per key: top chunk (kNone: empty), entries in it
    Buffer<std::uint32_t> entries_;          // the chunk pool (pages touched as chunks are first used)
    std::vector<std::uint32_t> below_;       // per chunk: the next chunk down its stack
    std::vector<std::uint32_t> free_;
    std::uint32_t fresh_ = 0;                // chunks below this index have been used
    std::vector<std::uint64_t> words_, summary_;
};

// Per node in creation order (numbered from 1), the attributes of its full CC; the bbox in
// padded coordinates with x1, y1 the largest coordinate inside. Few arrays, each on huge pages
// (written as nodes close, at ids scattered over the recent ones; each array wastes at most one
// partly written huge page).
struct Size {
    std::uint32_t area, perimeter;
};
struct Box {
    std::uint32_t x0, y0, x1, y1;
};
struct Flooded {
    std::uint32_t count = 0;
    std::uint32_t root = 0;
    Buffer<std::uint32_t> parent;
    Buffer<std::uint16_t> key;
    Buffer<Size> size;
    Buffer<Box> box;
};

// An open component on the flooding stack with the attributes gathered so far.
struct Open {
    std::uint32_t node;
    std::uint16_t key;
    std::uint32_t area;
    std::uint32_t x0, y0, x1, y1;
    std::int32_t perimeter;
};

inline Open open_node(std::uint32_t node, std::uint16_t key) {
    return {node, key, 0, std::numeric_limits<std::uint32_t>::max(), std::numeric_limits<std::uint32_t>::max(), 0, 0,
            0};
}

inline void absorb(Open& into, const Open& child) {
    into.area += child.area;
    into.x0 = std::min(into.x0, child.x0);
    into.y0 = std::min(into.y0, child.y0);
    into.x1 = std::max(into.x1, child.x1);
    into.y1 = std::max(into.y1, child.y1);
    into.perimeter += child.perimeter;
}

// Non-recursive flooding (in the style of Nister and Stewenius' linear-time MSER): descend
// to a regional minimum of the key, then grow components upwards through a bucket queue. The
// image is visited in a spatially coherent order, which keeps the working set in cache (a
// level-sorted union-find touches the image at random). Builds the tree of lower level sets
// of `key`; pixel_node (padded) gets each pixel's node in creation order. Each pixel is
// assigned its node exactly once, when its neighbours are all seen: its area, bbox and
// perimeter share go to the open component then, and a closed component hands its totals on
// to its parent, so no attribute pass over the image is needed.
template <int Connectivity, bool Packed>
Flooded flood(const std::uint16_t* levels, bool invert, std::uint32_t width, std::uint32_t height, int max_key,
              std::vector<std::uint32_t>& pixel_node) {
    // Work on a copy padded by one pixel on every side: neighbours then need neither bounds
    // checks nor coordinates. The reached flag: for 8-bit keys (Packed) bit 8 of pkey, read
    // with the key at no extra cost; otherwise pixel_node (0 = not reached yet). The border is
    // marked reached. The border's key is the highest one, so that it counts as
    // outside every CC in the perimeter deltas, except for the root's (fixed at the end).
    const std::uint32_t pw = width + 2;
    const std::size_t padded = std::size_t(pw) * (height + 2);
    const std::size_t n = std::size_t(width) * height;
    constexpr std::uint16_t kFlag = Packed ? 0x100 : 0;
    constexpr std::uint16_t kMask = Packed ? 0xff : 0xffff;
    const std::uint16_t border_key = std::uint16_t(max_key | kFlag);
    constexpr std::uint32_t kReached = std::numeric_limits<std::uint32_t>::max();
    Buffer<std::uint16_t> pkey(padded, true, true);
    pixel_node.clear();
    reserve_huge(pixel_node, padded);
    pixel_node.resize(padded, 0);
    std::uint32_t* pn = pixel_node.data();
    std::fill_n(pkey.data(), pw, border_key);
    std::fill_n(pkey.data() + padded - pw, pw, border_key);
    std::fill_n(pn, pw, kReached);
    std::fill_n(pn + padded - pw, pw, kReached);
    for (std::uint32_t y = 0; y < height; ++y) {
        const std::size_t row = std::size_t(y + 1) * pw + 1;
        const std::uint16_t* src = levels + std::size_t(y) * width;
        std::uint16_t* dst = pkey.data() + row;
        dst[-1] = dst[width] = border_key;
        pn[row - 1] = pn[row + width] = kReached;
        if (invert)
            for (std::uint32_t x = 0; x < width; ++x) dst[x] = std::uint16_t(max_key - src[x]);
        else
            std::copy(src, src + width, dst);
    }
    const std::int32_t w = std::int32_t(pw);
    constexpr int kCount = Connectivity;
    const std::int32_t offset[8] = {1, w, -1, -w, w + 1, w - 1, -w - 1, -w + 1};
    // Row of a padded index without a division: floor(p * m / 2^s), exact for p < 2^28.
    const unsigned shift = 29 + unsigned(std::bit_width(pw - 1));
    const std::uint64_t magic = ((std::uint64_t(1) << shift) + pw - 1) / pw;

    Flooded out;
    out.parent = Buffer<std::uint32_t>(n + 1, true);
    out.key = Buffer<std::uint16_t>(n + 1, true);
    out.size = Buffer<Size>(n + 1, true);
    out.box = Buffer<Box>(n + 1, true);
    std::uint32_t count = 0;
    auto new_id = [&] { return ++count; };
    auto close = [&](const Open& c, std::uint32_t parent) {
        out.parent[c.node] = parent;
        out.key[c.node] = c.key;
        out.size[c.node] = {c.area, std::uint32_t(c.perimeter)};
        out.box[c.node] = {c.x0, c.y0, c.x1, c.y1};
    };

    BoundaryQueue queue(max_key, n);
    std::vector<Open> stack;
    stack.reserve(std::size_t(max_key) + 2);  // keys strictly increase down the stack

    std::uint32_t p = pw + 1;  // pixel (0, 0)
    int next = 0;
    if (Packed)
        pkey[p] |= kFlag;
    else
        pn[p] = kReached;
    stack.push_back(open_node(new_id(), pkey[p] & kMask));
    for (;;) {
        bool descended = false;
        const std::uint16_t kp = pkey[p] & kMask;
        for (; next < kCount; ++next) {
            const std::uint32_t q = std::uint32_t(std::int32_t(p) + offset[next]);
            std::uint16_t kq = pkey[q];
            if (Packed) {
                if (kq & kFlag) continue;
                pkey[q] = kq | kFlag;
            } else {
                if (pn[q] != 0) continue;
                pn[q] = kReached;
            }
            if (kq < kp) {
                // A lower neighbour: park p (resuming after this neighbour) and go down first.
                queue.push(kp, p | std::uint32_t(next + 1) << kNeighbourShift);
                p = q;
                next = 0;
                stack.push_back(open_node(new_id(), kq));
                descended = true;
                break;
            }
            queue.push(kq, q);
        }
        if (descended) continue;
        {
            Open& top = stack.back();
            pn[p] = top.node;
            const std::uint32_t y = std::uint32_t((std::uint64_t(p) * magic) >> shift);
            const std::uint32_t x = p - y * pw;
            ++top.area;
            top.x0 = std::min(top.x0, x);
            top.x1 = std::max(top.x1, x);
            top.y0 = std::min(top.y0, y);
            top.y1 = std::max(top.y1, y);
            // Each 4-neighbour edge: +1 while the neighbour is outside the CCs holding p (higher
            // key, or the border), -1 once it has joined them (lower key); equal keys share a
            // node and cancel out. Summed over a CC, this is its perimeter.
            const std::uint16_t a = pkey[p + 1] & kMask, b = pkey[p - 1] & kMask, c = pkey[p + pw] & kMask,
                                d = pkey[p - pw] & kMask;
            top.perimeter += (int(a > kp) - int(a < kp)) + (int(b > kp) - int(b < kp)) +
                             (int(c > kp) - int(c < kp)) + (int(d > kp) - int(d < kp));
        }
        std::uint32_t entry = 0, following = 0;
        if (!queue.pop_lowest(entry, following)) break;
        {
            const std::uint32_t f = following & kPixelMask;
            __builtin_prefetch(pkey.data() + f - pw, 1);
            __builtin_prefetch(pkey.data() + f, 1);
            __builtin_prefetch(pkey.data() + f + pw, 1);
            __builtin_prefetch(pn + f, 1);
        }
        p = entry & kPixelMask;
        next = int(entry >> kNeighbourShift);
        const std::uint16_t k = pkey[p] & kMask;
        // Close every open component below k: each either merges into the one beneath it or
        // gets a new parent node at level k.
        while (stack.back().key < k) {
            const Open top = stack.back();
            stack.pop_back();
            if (stack.empty() || k < stack.back().key) {
                const std::uint32_t id = new_id();
                close(top, id);
                Open up = top;
                up.node = id;
                up.key = k;
                stack.push_back(up);
                break;
            }
            close(top, stack.back().node);
            absorb(stack.back(), top);
        }
    }
    for (std::size_t i = stack.size(); i-- > 1;) {
        close(stack[i], stack[i - 1].node);
        absorb(stack[i - 1], stack[i]);
    }
    close(stack[0], stack[0].node);
    out.count = count;
    out.root = stack[0].node;
    // The border pixels of the root's level were counted as inside; the image's perimeter is known.
    out.size[out.root].perimeter = 2 * (width + height);
    return out;
}

}  // namespace

ComponentTree build_component_tree(const std::uint16_t* levels, std::uint32_t width, std::uint32_t height,
                                   int bit_depth, TreeKind kind, int connectivity) {
    const std::size_t n = std::size_t(width) * height;
    const int max_value = bit_depth == 8 ? 255 : 65535;
    ComponentTree result;
    if (n == 0) return result;

    // The flooding builds the tree of lower level sets of its key: the level itself for a
    // min-tree, its complement for a max-tree, so one engine serves both.
    const bool invert = kind == TreeKind::Max;

    if ((std::size_t(width) + 2) * (std::size_t(height) + 2) > kPixelMask)
        fail(kExitData, "image too large for the tree builder (at most 2^28 pixels)");
    std::vector<std::uint32_t> pixel_node;
    Flooded f = bit_depth == 8
                    ? (connectivity == 4 ? flood<4, true>(levels, invert, width, height, max_value, pixel_node)
                                         : flood<8, true>(levels, invert, width, height, max_value, pixel_node))
                    : (connectivity == 4 ? flood<4, false>(levels, invert, width, height, max_value, pixel_node)
                                         : flood<8, false>(levels, invert, width, height, max_value, pixel_node));

    // Renumber by descending key (creation order among equals), so that every parent precedes
    // its children (a parent's key is strictly higher): ascending level for a max-tree.
    const std::uint32_t count = f.count;
    Buffer<std::uint32_t> rank(std::size_t(count) + 1, true);
    // After the ranking, start[v] is the end of the run of nodes with key max_value - v.
    std::vector<std::uint32_t> start(std::size_t(max_value) + 2, 0);
    {
        for (std::uint32_t i = 1; i <= count; ++i) ++start[std::size_t(max_value - f.key[i]) + 1];
        for (int v = 0; v <= max_value; ++v) start[v + 1] += start[v];
        for (std::uint32_t i = 1; i <= count; ++i) rank[i] = start[max_value - f.key[i]]++;
    }
    f.key.release();
    // Drop the padding and renumber in one pass (every row moves towards the front).
    {
        const std::uint32_t pw = width + 2;
        std::uint32_t* pn = pixel_node.data();
        for (std::uint32_t y = 0; y < height; ++y) {
            const std::uint32_t* src = pn + std::size_t(y + 1) * pw + 1;
            std::uint32_t* dst = pn + std::size_t(y) * width;
            for (std::uint32_t x = 0; x < width; ++x) dst[x] = rank[src[x]];
        }
        pixel_node.resize(n);
    }
    NodeArrays& t = result.nodes;
    // The attributes move to their new places in creation order: sequential reads, and the
    // writes form one sequential stream per level (ranks grow in creation order within a
    // level), which the caches absorb, unlike a gather in new order, which reads at random.
    auto sized = [count](auto& v) {
        reserve_huge(v, count);
        v.resize(count);
    };
    sized(t.parent);
    for (std::uint32_t i = 1; i <= count; ++i) t.parent[rank[i]] = rank[f.parent[i]];
    f.parent.release();
    reserve_huge(t.level, count);
    for (int v = 0; v <= max_value; ++v)
        t.level.insert(t.level.end(), start[v] - t.level.size(),
                       std::uint16_t(kind == TreeKind::Max ? v : max_value - v));
    start = {};
    sized(t.area);
    sized(t.perimeter);
    for (std::uint32_t i = 1; i <= count; ++i) {
        const Size z = f.size[i];
        t.area[rank[i]] = z.area;
        t.perimeter[rank[i]] = z.perimeter;
    }
    f.size.release();
    // Padded coordinates: x0 - 1 is the first column, x1 (the last padded column) one past the last.
    sized(t.x0);
    sized(t.y0);
    sized(t.x1);
    sized(t.y1);
    for (std::uint32_t i = 1; i <= count; ++i) {
        const Box z = f.box[i];
        const std::uint32_t r = rank[i];
        t.x0[r] = z.x0 - 1;
        t.y0[r] = z.y0 - 1;
        t.x1[r] = z.x1;
        t.y1[r] = z.y1;
    }
    f.box.release();
    rank.release();
    reserve_huge(t.depth, count);
    t.depth.push_back(0);
    for (std::uint32_t i = 1; i < count; ++i) t.depth.push_back(t.depth[t.parent[i]] + 1);
    reserve_huge(t.child_offset, std::size_t(count) + 2);  // build_children assigns into these (one spare)
    reserve_huge(t.children, count - 1);
    build_children(t);
    result.pixel_node = std::move(pixel_node);
    return result;
}

void simplify_tree(ComponentTree& tree, const std::vector<std::uint8_t>& keep) {
    NodeArrays& t = tree.nodes;
    const std::size_t n = t.size();
    std::vector<std::uint32_t> rep(n);
    NodeArrays out;
    std::uint32_t count = 0;
    for (std::size_t i = 0; i < n; ++i) {
        if (i == 0 || keep[i]) {
            rep[i] = count++;
            out.parent.push_back(i == 0 ? 0 : rep[t.parent[i]]);
            out.level.push_back(t.level[i]);
            out.area.push_back(t.area[i]);
            out.x0.push_back(t.x0[i]);
            out.y0.push_back(t.y0[i]);
            out.x1.push_back(t.x1[i]);
            out.y1.push_back(t.y1[i]);
            out.perimeter.push_back(t.perimeter[i]);
            out.depth.push_back(i == 0 ? 0 : out.depth[out.parent.back()] + 1);
        } else {
            rep[i] = rep[t.parent[i]];
        }
    }
    for (auto& node : tree.pixel_node) node = rep[node];
    build_children(out);
    t = std::move(out);
}

std::vector<std::uint16_t> select_layers(const std::uint16_t* levels, std::size_t count, int bit_depth,
                                         TreeKind kind, int layers, int interval) {
    const int max_value = bit_depth == 8 ? 255 : 65535;
    std::vector<double> cumulative(std::size_t(max_value) + 1, 0.0);
    for (std::size_t p = 0; p < count; ++p)
        cumulative[kind == TreeKind::Max ? levels[p] : max_value - levels[p]] += 1.0;
    int lowest = -1, highest = 0;
    for (int v = 0; v <= max_value; ++v) {
        if (cumulative[v] > 0) {
            if (lowest < 0) lowest = v;
            highest = v;
        }
    }
    // occupied_from[v]: the lowest level >= v that some pixel has. Selecting a level where no
    // pixel lies selects the threshold set of the next occupied level (the same node), so it is
    // recorded and counted as that level: every selected level then has a node of its own.
    std::vector<int> occupied_from(std::size_t(max_value) + 2, max_value + 1);
    for (int v = max_value; v >= 0; --v) occupied_from[v] = cumulative[v] > 0 ? v : occupied_from[v + 1];
    for (int v = 1; v <= max_value; ++v) cumulative[v] += cumulative[v - 1];
    for (double& c : cumulative) c /= double(count);
    // In 64 bits: an interval past the level range selects nothing (and must not overflow).
    const std::int64_t step = std::max<std::int64_t>(1, std::int64_t(interval) * (bit_depth == 8 ? 1 : 257));

    auto detect = [&](double tau, std::vector<int>* chosen) {
        int selected = 0, last = lowest;
        std::int64_t i = lowest, s = step;
        while (i + s <= highest) {
            if (cumulative[std::size_t(i + s)] - cumulative[std::size_t(i)] > tau) {
                const int level = occupied_from[std::size_t(i + s)];
                if (level != last) {
                    if (chosen) chosen->push_back(level);
                    ++selected;
                    last = level;
                }
                i += s;
                s = step;
            } else {
                ++s;
            }
        }
        return selected;
    };

    // Bisection: the count falls as tau grows. Keep the best tau with count <= layers.
    double lo = 0.0, hi = 0.5, best_tau = 0.5;
    int best_count = detect(hi, nullptr);
    for (int iteration = 0; iteration < 100 && best_count != layers; ++iteration) {
        const double mid = 0.5 * (lo + hi);
        const int c = detect(mid, nullptr);
        if (c > layers) {
            lo = mid;
        } else {
            hi = mid;
            if (c > best_count || c == layers) {
                best_count = c;
                best_tau = mid;
            }
        }
    }
    std::vector<int> chosen{lowest};
    detect(best_tau, &chosen);
    std::vector<std::uint16_t> result;
    for (int k : chosen) result.push_back(std::uint16_t(kind == TreeKind::Max ? k : max_value - k));
    std::sort(result.begin(), result.end());
    result.erase(std::unique(result.begin(), result.end()), result.end());
    return result;
}

void quantize_tree_levels(ComponentTree& tree, const std::vector<std::uint16_t>& selected, TreeKind kind) {
    NodeArrays& t = tree.nodes;
    const std::size_t n = t.size();
    if (n == 0 || selected.empty()) return;
    // For a max-tree, map[l] = largest selected level <= l; for a min-tree the smallest >= l.
    std::vector<std::uint16_t> map(65536);
    std::vector<std::uint8_t> is_selected(65536, 0);
    for (auto l : selected) is_selected[l] = 1;
    if (kind == TreeKind::Max) {
        std::uint16_t current = selected.front();
        for (std::size_t l = 0; l < map.size(); ++l) {
            if (is_selected[l]) current = std::uint16_t(l);
            map[l] = current;
        }
    } else {
        std::uint16_t current = selected.back();
        for (std::size_t l = map.size(); l-- > 0;) {
            if (is_selected[l]) current = std::uint16_t(l);
            map[l] = current;
        }
    }
    std::vector<std::uint8_t> keep(n, 1);
    for (std::size_t i = 0; i < n; ++i) t.level[i] = map[t.level[i]];
    for (std::size_t i = 1; i < n; ++i) keep[i] = t.level[i] != t.level[t.parent[i]];
    simplify_tree(tree, keep);
}

std::vector<std::uint16_t> levels_from_pixel_map(const NodeArrays& nodes, const std::vector<std::uint32_t>& pixel_node,
                                                 const std::vector<std::uint8_t>& removed) {
    // Per node, the level it shows: parents come first, so a removed node takes its parent's.
    std::vector<std::uint16_t> shown(nodes.level);
    if (removed.size() == shown.size())
        for (std::size_t n = 1; n < shown.size(); ++n)
            if (removed[n] != 0) shown[n] = shown[nodes.parent[n]];
    std::vector<std::uint16_t> out(pixel_node.size());
    for (std::size_t p = 0; p < out.size(); ++p) out[p] = shown[pixel_node[p]];
    return out;
}

}  // namespace spt
