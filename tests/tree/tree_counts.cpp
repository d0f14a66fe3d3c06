// Test helper: prints the node count of each channel's tree, as JSON, for comparison with
// scikit-image's max_tree in check_skimage_counts.py.
#include <iostream>
#include <string>

#include "spt/component_tree.hpp"
#include "spt/image_io.hpp"

int main(int argc, char** argv) {
    if (argc != 4) {
        std::cerr << "usage: tree_counts IMAGE 4|8 max|min\n";
        return 64;
    }
    spt::ImageReadOptions options;
    options.to_gray = true;
    const spt::PlaneImage image = spt::read_image(argv[1], options);
    const int connectivity = std::stoi(argv[2]);
    const spt::TreeKind kind = std::string(argv[3]) == "min" ? spt::TreeKind::Min : spt::TreeKind::Max;
    const auto tree = spt::build_component_tree(image.planes[0].data(), image.width, image.height, image.bit_depth,
                                                kind, connectivity);
    std::cout << "{\"nodes\": " << tree.nodes.size() << ", \"bit_depth\": " << int(image.bit_depth) << "}\n";
    return 0;
}
