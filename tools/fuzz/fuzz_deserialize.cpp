// libFuzzer target for spt::deserialize. Two modes in one binary, chosen by the environment
// variable SPT_FUZZ_FIX_CHECKSUMS (set by the second ctest): without it, bytes go to the reader
// as they are (exercises the header and chunk walk); with it, the header and every chunk
// checksum are recomputed first, so mutations reach the payload parsers, zstd and Draco.
// Either way the reader must return a valid document or throw spt::Error(kExitData).
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <xxhash.h>

#include "spt/container.hpp"
#include "spt/errors.hpp"

namespace {

std::uint64_t load64(const std::uint8_t* p) {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= std::uint64_t{p[i]} << (8 * i);
    return v;
}
void store64(std::uint8_t* p, std::uint64_t v) {
    for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

void fix_checksums(std::vector<std::uint8_t>& b) {
    if (b.size() < spt::kHeaderSize) return;
    store64(b.data() + 20, XXH64(b.data(), 20, 0));
    std::size_t pos = spt::kHeaderSize;
    while (b.size() - pos >= spt::kChunkHeaderSize + spt::kChunkTrailerSize) {
        const std::uint64_t len = load64(b.data() + pos + 8);
        if (len > b.size() - pos - spt::kChunkHeaderSize - spt::kChunkTrailerSize) return;
        const std::size_t body = spt::kChunkHeaderSize + static_cast<std::size_t>(len);
        store64(b.data() + pos + body, XXH64(b.data() + pos, body, 0));
        pos += body + spt::kChunkTrailerSize;
    }
}

void check_document(const spt::Document& doc) {
    // Spot-check invariants a consumer relies on; abort (a finding) if the reader let one through.
    for (const auto& ch : doc.channels) {
        const auto& t = ch.tree;
        for (std::size_t i = 1; i < t.size(); ++i)
            if (t.parent[i] >= i) std::abort();
        if (t.child_offset.size() != t.size() + 1) std::abort();
        for (std::uint32_t id : ch.pixel_node)
            if (id >= t.size()) std::abort();
        if (ch.has_splines && ch.splines.node_spline_offset.size() != t.size() + 1) std::abort();
    }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    static const bool fix = std::getenv("SPT_FUZZ_FIX_CHECKSUMS") != nullptr;
    std::vector<std::uint8_t> bytes(data, data + size);
    if (fix) fix_checksums(bytes);
    try {
        const spt::Document doc = spt::deserialize(bytes, "fuzz");
        check_document(doc);
        // What was read must write and read back to the same bytes.
        const auto again = spt::serialize(doc);
        if (spt::serialize(spt::deserialize(again, "fuzz2")) != again) std::abort();
    } catch (const spt::Error& e) {
        if (e.exit_code != spt::kExitData) std::abort();
    }
    return 0;
}
