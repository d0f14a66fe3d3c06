// Whole documents to image files: every channel rendered, colour planes converted back to RGB
// and float inputs mapped back to their range (shared by reconstruct, edit and the benches).
#pragma once

#include <string>

#include "spt/document.hpp"
#include "spt/image_io.hpp"
#include "spt/render.hpp"

namespace spt {

// Throws spt::Error(kExitData) for a container of no pixels (width or height 0), which the
// format allows but no image file can hold.
void require_pixels(const Document& doc);

// The planes of doc's channels: make(channel) for those an image file holds (plane_is_written),
// or for all of them with every_plane; the others left empty.
template <class Make>
PlaneImage document_planes(const Document& doc, bool every_plane, Make&& make) {
    PlaneImage planes;
    planes.width = doc.width;
    planes.height = doc.height;
    planes.bit_depth = doc.bit_depth;
    for (const Channel& c : doc.channels) planes.names.push_back(c.name);
    for (std::size_t i = 0; i < doc.channels.size(); ++i)
        planes.planes.push_back(every_plane || plane_is_written(planes.names, i) ? make(doc.channels[i])
                                                                                 : std::vector<std::uint16_t>{});
    return planes;
}

// The channels an image file holds rendered from their splines, the others left empty
// (options.node_subset is ignored here). Throws spt::Error(kExitData) if a channel has no
// splines, or for a container of no pixels or no channels.
PlaneImage render_document(const Document& doc, const RenderOptions& options = {});

// The planes' colour as 8-bit RGB (w*h*3; gray repeated, alpha left out, 16-bit levels cut to
// their high byte): the preview that highlights and overlays are drawn on.
std::vector<std::uint8_t> preview_rgb8(const PlaneImage& planes);

// The input's display orientation recorded in META (input.orientation, 2..8), else 1.
int document_orientation(const Document& doc);

// Writes planes of `doc` as an image: gray / RGB(A) at the document's bit depth, EXR back
// through the float range recorded in META. Atomic.
void write_document_image(const std::string& path, const Document& doc, const PlaneImage& planes);
// The same, left under a temporary name beside `path` for commit_staged (edit --batch).
StagedFile stage_document_image(const std::string& path, const Document& doc, const PlaneImage& planes);

}  // namespace spt
