// Internal: decompression of one zstd frame of a known size, with memory that follows the data.
#pragma once

#include <zstd.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace spt::detail {

// The densest zstd block (RLE: a 3-byte header and one byte) yields at most 128 KiB, so a frame of
// n bytes decodes to less than 32768 (n + 4) bytes; a larger claim is damage, refused at once.
inline bool zstd_size_possible(std::size_t stored, std::uint64_t size) {
    return size / 32768 <= std::uint64_t(stored) + 4;
}

// Decodes `src`, which must be exactly one zstd frame of `size` bytes, into `out`. A frame header
// may claim any size: the buffer is reserved in full only when the claim is within 32x of the
// input; past that it grows with what the stream really yields, so a few hundred damaged bytes
// cannot make the reader reserve gigabytes. False if the frame is damaged or of another size.
inline bool zstd_decompress_exact(std::span<const std::uint8_t> src, std::size_t size, std::vector<std::uint8_t>& out) {
    out.clear();
    if (!zstd_size_possible(src.size(), size)) return false;
    if (ZSTD_findFrameCompressedSize(src.data(), src.size()) != src.size()) return false;  // one frame, nothing after it
    const std::size_t reserve_at_once = 32 * src.size() + (std::size_t(1) << 20);
    if (size <= reserve_at_once) {
        out.resize(size);
        const std::size_t n = ZSTD_decompress(out.data(), out.size(), src.data(), src.size());
        return !ZSTD_isError(n) && n == size;
    }
    ZSTD_DCtx* dctx = ZSTD_createDCtx();
    if (dctx == nullptr) return false;
    out.resize(reserve_at_once);
    ZSTD_inBuffer in{src.data(), src.size(), 0};
    ZSTD_outBuffer ob{out.data(), out.size(), 0};
    bool ok = false;
    for (;;) {
        const std::size_t in_before = in.pos, out_before = ob.pos;
        const std::size_t r = ZSTD_decompressStream(dctx, &ob, &in);
        if (ZSTD_isError(r)) break;
        if (r == 0) {  // the frame is complete: nothing may follow it, and it must fill `size`
            ok = in.pos == in.size && ob.pos == size;
            break;
        }
        if (ob.pos == ob.size && ob.size < size) {
            out.resize(std::min(size, 2 * ob.size));
            ob.dst = out.data();
            ob.size = out.size();
        } else if (in.pos == in_before && ob.pos == out_before) {
            break;  // no progress: the input ended inside the frame, or it decodes past `size`
        }
    }
    ZSTD_freeDCtx(dctx);
    if (!ok) out.clear();
    return ok;
}

}  // namespace spt::detail
