// Writes the golden files of the current format version into DIR (tests/golden/), and the
// hand-made variants (files already in tests/golden/ are kept: copy only the new ones).
#include <cstdio>
#include <string>

#include "spt/container.hpp"
#include "test_docs.hpp"

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: spt_golden_gen DIR\n");
        return 64;
    }
    const std::string dir = argv[1];
    try {
        // Format 1.1 (the v1.0-* files were written by the 1.0 writer and stay as they are).
        spt::write_container(spt::test::make_shared_document(), dir + "/v1.1-shared.spt");
        // Hand-made variants: a newer minor with an unknown ancillary chunk, a newer major, and
        // an unknown critical chunk.
        const auto minimal = spt::serialize(spt::test::make_minimal_document());
        const auto info = spt::list_chunks(minimal, "minimal");
        auto rebuild = [&](std::vector<std::uint8_t> out, const char* extra_type) {
            for (std::size_t i = 0; i < info.chunks.size(); ++i) {
                const auto& c = info.chunks[i];
                if (extra_type && i + 1 == info.chunks.size()) {
                    const std::string p = "payload of a chunk from the future";
                    spt::append_chunk(out, extra_type, 0, std::span(reinterpret_cast<const std::uint8_t*>(p.data()), p.size()), p.size());
                }
                const auto b = minimal.begin() + static_cast<std::ptrdiff_t>(c.offset);
                out.insert(out.end(), b, b + static_cast<std::ptrdiff_t>(spt::kChunkHeaderSize + c.stored_length + spt::kChunkTrailerSize));
            }
            return out;
        };
        spt::write_file_atomic(dir + "/v1.3-future-ancillary.spt", rebuild(spt::make_header(1, 3, 0), "fUTR"));
        spt::write_file_atomic(dir + "/v2.0-future-major.spt", rebuild(spt::make_header(2, 0, 0), nullptr));
        spt::write_file_atomic(dir + "/v1.1-unknown-critical.spt", rebuild(spt::make_header(1, 1, 0), "FUTR"));
    } catch (const spt::Error& e) {
        std::fprintf(stderr, "spt_golden_gen: %s\n", e.what());
        return e.exit_code;
    }
    return 0;
}
