// The `tree` stage: an image's planes -> a document with one component tree per plane.
#pragma once

#include <string>

#include "spt/document.hpp"
#include "spt/image_io.hpp"

namespace spt {

struct TreeParams {
    TreeKind kind = TreeKind::Max;
    int connectivity = 8;
    double min_area = 0.0;  // fraction of the image area; smaller nodes merge into their parent
    int layers = 0;         // 0 = keep every level
    int interval = 5;       // just-distinguishable interval d of the layer selection
    bool lossless = false;  // keep the pixel-to-node map in the archival container
};

nlohmann::json tree_params_json(const TreeParams& params);

// Records in META's tree stage the read options that change the planes (--gray; only when set,
// so that other containers keep their bytes).
inline void record_read_options(Document& doc, const ImageReadOptions& read) {
    if (read.to_gray) doc.meta["stages"]["tree"]["gray"] = true;
}

// Builds every plane's tree (planes in parallel, deterministic) and the META provenance.
Document build_tree_document(const PlaneImage& image, const TreeParams& params, const std::string& input_name,
                             const std::string& input_hash, int threads);

}  // namespace spt
