// Icicle plot speed (issue #7: a 50,000-node tree in under a second). Times, best and median of
// N runs, of the scene (layout + narrow-run merging + colours), the PNG raster, and the SVG text,
// on (a) scikit-image's camera as a 4-connected max-tree (48,999 nodes, no area filter) and
// (b) a random 50,000-node tree, or on the first channel of a given container.
// Usage: icicle_bench [IN.spt | IMAGE] [REPEATS] [WIDTH HEIGHT]
#include <algorithm>
#include <chrono>
#include <iostream>

#include "spt/component_tree.hpp"
#include "spt/container.hpp"
#include "spt/icicle.hpp"
#include "spt/image_io.hpp"
#include "random_tree.hpp"  // tests/icicle

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

spt::Channel from_image(const std::string& path) {
    spt::ImageReadOptions ro;
    ro.to_gray = true;
    const spt::PlaneImage img = spt::read_image(path, ro);
    spt::ComponentTree t = spt::build_component_tree(img.planes[0].data(), img.width, img.height, img.bit_depth,
                                                     spt::TreeKind::Max, 4);
    spt::Channel c;
    c.name = "gray";
    c.tree = std::move(t.nodes);
    return c;
}

void run(const std::string& name, const spt::Channel& c, int bit_depth, int repeats, int width, int height) {
    spt::IcicleOptions o;
    o.width = width;
    o.height = height;
    o.bit_depth = bit_depth;
    std::vector<double> scene_ms, raster_ms, svg_ms, total_ms;
    std::size_t items = 0, svg_bytes = 0;
    for (int r = 0; r < repeats; ++r) {
        auto t0 = Clock::now();
        const spt::IcicleScene s = spt::build_icicle_scene(c, o);
        scene_ms.push_back(ms_since(t0));
        auto t1 = Clock::now();
        const auto rgb = spt::rasterize_icicle(s, c);
        raster_ms.push_back(ms_since(t1));
        total_ms.push_back(ms_since(t0));
        auto t2 = Clock::now();
        const std::string svg = spt::icicle_svg_document(s, c);
        svg_ms.push_back(ms_since(t2));
        items = s.items.size();
        svg_bytes = svg.size();
        if (rgb.empty()) std::cerr << "empty raster\n";
    }
    auto report = [&](const char* what, std::vector<double> v) {
        std::sort(v.begin(), v.end());
        std::cout << "  " << what << ": best " << v.front() << " ms, median " << v[v.size() / 2] << " ms\n";
    };
    std::cout << name << ": " << c.tree.size() << " nodes, " << items << " items drawn, " << width << "x" << height
              << ", SVG " << svg_bytes << " bytes\n";
    report("scene (layout, merging, colours)", scene_ms);
    report("PNG raster", raster_ms);
    report("scene + raster (the PNG plot)", total_ms);
    report("SVG text", svg_ms);
}
}  // namespace

int main(int argc, char** argv) {
    const std::string input = argc > 1 ? argv[1] : "/usr/lib/python3/dist-packages/skimage/data/camera.png";
    const int repeats = argc > 2 ? std::max(1, std::stoi(argv[2])) : 7;
    const int width = argc > 4 ? std::stoi(argv[3]) : 1024, height = argc > 4 ? std::stoi(argv[4]) : 600;
    try {
        if (input.size() > 4 && input.substr(input.size() - 4) == ".spt") {
            const spt::Document doc = spt::read_container(input);
            run(input + " (channel " + doc.channels.at(0).name + ")", doc.channels.at(0), doc.bit_depth, repeats, width, height);
        } else {
            run(input + " (4-connected max-tree, all nodes)", from_image(input), 8, repeats, width, height);
        }
        run("random tree", spt::test::random_tree(50000), 16, repeats, width, height);
    } catch (const std::exception& e) {
        std::cerr << "icicle_bench: " << e.what() << "\n";
        return 65;
    }
    return 0;
}
