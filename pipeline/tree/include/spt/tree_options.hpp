// Command-line options of the tree stage, shared by `tree`, `encode` and `make`.
#pragma once

#include <CLI/CLI.hpp>

#include "spt/cli_checks.hpp"

#include "spt/image_io.hpp"
#include "spt/tree_stage.hpp"

namespace spt {

struct TreeCli {
    TreeParams params;
    ImageReadOptions read;
    std::string kind = "max";
    void resolve() { params.kind = kind == "max" ? TreeKind::Max : TreeKind::Min; }
};

inline void add_tree_options(CLI::App& app, TreeCli& cli) {
    cli.kind = cli.params.kind == TreeKind::Max ? "max" : "min";
    app.add_option("--tree", cli.kind, "max (upper level sets) or min (lower level sets)")
        ->check(CLI::IsMember({"max", "min"}))->capture_default_str();
    app.add_option("--connectivity", cli.params.connectivity, "Pixel connectivity, 4 or 8")
        ->check(CLI::IsMember({4, 8}))->capture_default_str();
    app.add_option("--min-area", cli.params.min_area,
                   "Nodes smaller than this fraction of the image area merge into their parent")
        ->check(spt::kFraction)->capture_default_str();
    app.add_option("--layers", cli.params.layers, "Keep L levels chosen from the cumulative histogram (0 = all)")
        ->check(spt::kNonNegative)->capture_default_str();
    app.add_option("--interval", cli.params.interval, "Just-distinguishable interval d of the layer selection")
        ->check(spt::kPositive)->capture_default_str();
    app.add_flag("--lossless", cli.params.lossless,
                 "Keep the pixel-to-node map: `reconstruct --source tree` gives the tree's planes back exactly "
                 "(the input's samples unless --min-area or --layers merged nodes; encode then leaves its "
                 "preset's filters off unless they are given)");
    app.add_flag("--gray", cli.read.to_gray, "Use only the luma of a colour image");
    app.add_option("--max-pixels", cli.read.max_pixels, "Refuse images with more pixels than this")
        ->check(spt::kUnsigned64)
        ->capture_default_str();
}

}  // namespace spt
