// In-process edit speed: read a container, apply scripts, render, write a PNG, in one process
// (best of N), so the figure excludes process start-up (which, with Debian's OpenImageIO and its
// ~260 shared libraries, costs ~0.4 s of CPU per tool invocation on this machine).
// Usage: edit_inprocess IN.spt SCRIPT.json OUT.png [REPEATS]
#include <algorithm>
#include <chrono>
#include <iostream>

#include "spt/container.hpp"
#include "spt/edit.hpp"
#include "spt/render_image.hpp"

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }
}  // namespace

int main(int argc, char** argv) {
    if (argc < 4) {
        std::cerr << "usage: edit_inprocess IN.spt SCRIPT.json OUT.png [REPEATS]\n";
        return 64;
    }
    const int repeats = argc > 4 ? std::stoi(argv[4]) : 5;
    double best[5] = {1e30, 1e30, 1e30, 1e30, 1e30};  // read, edit, render, write, total
    for (int r = 0; r < repeats; ++r) {
        const auto t0 = Clock::now();
        auto t = t0;
        spt::Document doc = spt::read_container(argv[1]);
        const spt::edit::Script script = spt::edit::read_script(argv[2]);
        const double read = ms_since(t);
        t = Clock::now();
        spt::edit::SourceCache sources;
        spt::edit::apply_script(doc, script, sources);
        const double edit = ms_since(t);
        t = Clock::now();
        const spt::PlaneImage planes = spt::render_document(doc);
        const double render = ms_since(t);
        t = Clock::now();
        spt::write_document_image(argv[3], doc, planes);
        const double write = ms_since(t);
        const double parts[5] = {read, edit, render, write, ms_since(t0)};
        if (parts[4] < best[4]) std::copy(parts, parts + 5, best);
    }
    std::cout << "{\"read\": " << best[0] << ", \"edit\": " << best[1] << ", \"render\": " << best[2]
              << ", \"write_png\": " << best[3] << ", \"total\": " << best[4] << "}\n";
}
