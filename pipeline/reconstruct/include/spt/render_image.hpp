// Whole documents to image files: every channel rendered, colour planes converted back to RGB
// and float inputs mapped back to their range (shared by reconstruct, edit and the benches).
#pragma once

#include <string>

#include "spt/document.hpp"
#include "spt/image_io.hpp"
#include "spt/render.hpp"

namespace spt {

// The channels an image file holds (plane_is_written) rendered from their splines, the others
// left empty (options.node_subset is ignored here). Throws spt::Error(kExitData) if a channel
// has no splines.
// Throws spt::Error(kExitData) for a container of no pixels (width or height 0), which the
// format allows but no image file can hold.
void require_pixels(const Document& doc);

PlaneImage render_document(const Document& doc, const RenderOptions& options = {});

// The input's display orientation recorded in META (input.orientation, 2..8), else 1.
int document_orientation(const Document& doc);

// Writes planes of `doc` as an image: gray / RGB(A) at the document's bit depth, EXR back
// through the float range recorded in META. Atomic.
void write_document_image(const std::string& path, const Document& doc, const PlaneImage& planes);
// The same, left under a temporary name beside `path` for commit_staged (edit --batch).
StagedFile stage_document_image(const std::string& path, const Document& doc, const PlaneImage& planes);

}  // namespace spt
