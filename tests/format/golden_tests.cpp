// Golden files: containers written by earlier format versions must keep reading, with exactly
// the content below. Regenerate only when adding a new version's files (spt_golden_gen DIR).
#include <gtest/gtest.h>

#include "spt/container.hpp"
#include "spt/errors.hpp"
#include "test_docs.hpp"

#ifndef SPT_GOLDEN_DIR
#error "SPT_GOLDEN_DIR must be defined"
#endif

namespace spt {
namespace {

void check_golden(const std::string& file, const Document& expected) {
    const std::string path = std::string(SPT_GOLDEN_DIR) + "/" + file;
    const Document got = read_container(path);
    test::expect_same(expected, got);
}

TEST(Golden, V1_0_Full) { check_golden("v1.0-full.spt", test::make_full_document()); }
TEST(Golden, V1_0_Packed) { check_golden("v1.0-packed.spt", test::make_packed_document()); }
TEST(Golden, V1_0_Minimal) { check_golden("v1.0-minimal.spt", test::make_minimal_document()); }
TEST(Golden, V1_1_Shared) { check_golden("v1.1-shared.spt", test::make_shared_document()); }
// A 1.3 file with an unknown ancillary chunk: what a newer minor writer may produce.
TEST(Golden, V1_3_FutureAncillary) { check_golden("v1.3-future-ancillary.spt", test::make_minimal_document()); }

TEST(Golden, RefusedFiles) {
    for (const char* f : {"v2.0-future-major.spt", "v1.1-unknown-critical.spt"}) {
        try {
            (void)read_container(std::string(SPT_GOLDEN_DIR) + "/" + f);
            ADD_FAILURE() << f << " was accepted";
        } catch (const Error& e) {
            EXPECT_EQ(e.exit_code, kExitData) << e.what();
        }
    }
}

}  // namespace
}  // namespace spt
