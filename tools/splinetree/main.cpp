// splinetree STAGE ARGS...: runs splinetree-STAGE (git style), looked up first beside this
// executable, then on PATH.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "spt/container.hpp"  // (the format version only)

#ifndef SPLINETREE_VERSION
#define SPLINETREE_VERSION "0.0.0"
#endif

namespace {

struct Stage {
    const char* name;
    const char* summary;
};

constexpr Stage kStages[] = {
    {"tree", "image -> component tree per channel (max/min-tree, attributes, simplification)"},
    {"skeletonize", "per-node medial axes (skeleton branches of x, y, radius)"},
    {"fit-splines", "per-branch B-spline fit within a tolerance"},
    {"pack", "drop intermediates, quantize and entropy-code: the archival container"},
    {"encode", "tree + skeletonize + fit-splines + pack in one process"},
    {"reconstruct", "render a container back to an image (also overlays, masks, highlights)"},
    {"edit", "apply JSON edit scripts (global and local manipulations)"},
    {"inspect", "summary or JSON of a container, one node's attributes and branches"},
    {"icicle", "icicle plot of a tree (PNG/SVG), optionally beside the image"},
    {"locate", "the chain of nodes containing a pixel, deepest first"},
    {"augment", "random control-point perturbations rendered to N images (datasets)"},
    {"make", "the make-style driver with a content-addressed cache"},
};

void print_help() {
    std::cout << "splinetree " SPLINETREE_VERSION " - images as morphological trees of spline-based medial axes\n\n"
                 "usage: splinetree STAGE [ARGS...]    (each stage also runs as splinetree-STAGE)\n"
                 "       splinetree STAGE --help\n\nstages:\n";
    for (const auto& s : kStages) {
        std::string name = s.name;
        name.resize(13, ' ');
        std::cout << "  " << name << s.summary << "\n";
    }
    std::cout << "\nCommon flags: --help, --version, -q, -j/--threads N. Exit codes: 0 ok, 64 usage,\n"
                 "65 invalid data, 66 missing input, 73 cannot create output, 74 I/O error.\n";
}

}  // namespace

int main(int argc, char** argv) {
    if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h" || std::string(argv[1]) == "help") {
        print_help();
        return argc < 2 ? 64 : 0;
    }
    const std::string stage = argv[1];
    if (stage == "--version") {
        std::cout << "splinetree " SPLINETREE_VERSION " (container format " << spt::kFormatMajor << "." << spt::kFormatMinor
                  << ")\n";
        return 0;
    }
    const std::string program = "splinetree-" + stage;
    std::vector<char*> args;
    args.push_back(const_cast<char*>(program.c_str()));
    for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
    args.push_back(nullptr);

    // The stage's allocations on transparent huge pages (glibc >= 2.35; a no-op where THP is
    // off), one fault per 2 MiB instead of per 4 KiB, and blocks up to 32 MiB from the heap, which
    // those pages back, instead of separate 4 KiB-paged mappings (a first write to a 4 KiB page
    // costs 7-20 us on this VM). Decoding the paper camera container in a fresh process:
    // 72 -> 55 ms with the first, -> 17-20 ms with both; the max-tree's post-flood passes 43 -> 14 ms.
    std::string tunables = std::getenv("GLIBC_TUNABLES") != nullptr ? std::getenv("GLIBC_TUNABLES") : "";
    for (const char* setting : {"glibc.malloc.hugetlb=1", "glibc.malloc.mmap_threshold=33554432"}) {
        const std::string name(setting, std::strchr(setting, '='));
        if (tunables.find(name + "=") == std::string::npos) tunables += std::string(tunables.empty() ? "" : ":") + setting;
    }
    ::setenv("GLIBC_TUNABLES", tunables.c_str(), 1);
    std::error_code ec;
    const auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        const auto beside = self.parent_path() / program;
        if (::access(beside.c_str(), X_OK) == 0) ::execv(beside.c_str(), args.data());
    }
    ::execvp(program.c_str(), args.data());
    std::cerr << "splinetree: '" << stage << "' is not a splinetree stage (" << std::strerror(errno)
              << "); see 'splinetree --help'\n";
    return 64;
}
