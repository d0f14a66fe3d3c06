#include "spt/render_image.hpp"

#include "spt/errors.hpp"

namespace spt {

void require_pixels(const Document& doc) {
    if (doc.width == 0 || doc.height == 0)
        fail(kExitData, "the container's image is " + std::to_string(doc.width) + "x" + std::to_string(doc.height) +
                            " pixels: nothing to render");
}

PlaneImage render_document(const Document& doc, const RenderOptions& options) {
    require_pixels(doc);
    if (doc.channels.empty()) fail(kExitData, "the container has no channels: nothing to render");
    RenderOptions all = options;
    all.node_subset = {};
    for (const Channel& c : doc.channels)
        if (!c.has_splines) fail(kExitData, "channel " + c.name + " has no splines: nothing to render");
    return document_planes(doc, false, [&](const Channel& c) { return render_channel(c, int(doc.width), int(doc.height), all); });
}

std::vector<std::uint8_t> preview_rgb8(const PlaneImage& planes) {
    int channels = 0;
    const auto samples = planes_to_interleaved(planes, &channels);
    const int colour = channels >= 3 ? 3 : 1;
    const int shift = planes.bit_depth == 16 ? 8 : 0;
    const std::size_t pixels = std::size_t(planes.width) * planes.height;
    std::vector<std::uint8_t> rgb(pixels * 3);
    for (std::size_t p = 0; p < pixels; ++p)
        for (int k = 0; k < 3; ++k) rgb[p * 3 + k] = std::uint8_t(samples[p * channels + (colour == 3 ? k : 0)] >> shift);
    return rgb;
}

int document_orientation(const Document& doc) {
    // Older containers have none; any value but an integer 2..8 is ignored.
    const auto input = doc.meta.find("input");
    if (input == doc.meta.end() || !input->is_object() || !input->contains("orientation")) return 1;
    const auto& o = input->at("orientation");
    if (!o.is_number_integer() || o.get<long long>() < 1 || o.get<long long>() > 8) return 1;
    return o.get<int>();
}

StagedFile stage_document_image(const std::string& path, const Document& doc, const PlaneImage& planes) {
    int channels = 0;
    const auto samples = planes_to_interleaved(planes, &channels);
    ImageWriteOptions how;
    // The reader checked its shape: META input.float_range is [lo, hi] when present.
    const auto input = doc.meta.find("input");
    how.from_float = input != doc.meta.end() && input->is_object() && input->contains("float_range");
    if (how.from_float) {
        const auto& range = input->at("float_range");
        how.float_lo = range.at(0).get<double>();
        how.float_hi = range.at(1).get<double>();
    }
    how.last_is_alpha = channels == 2 || channels == 4;
    how.orientation = document_orientation(doc);
    return stage_image(path, doc.width, doc.height, channels, doc.bit_depth, samples, how);
}

void write_document_image(const std::string& path, const Document& doc, const PlaneImage& planes) {
    commit_staged(stage_document_image(path, doc, planes));
}

}  // namespace spt
