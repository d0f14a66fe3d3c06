// Where the tools find the OpenImageIO module that does all their image I/O.
#pragma once

#include <filesystem>

namespace spt {

// lib/splinetree beside the bin folder of the executable at `exe` (its real path, links resolved,
// as /proc/self/exe gives it): the same layout in the build tree and in an install prefix.
inline std::filesystem::path image_module_path(const std::filesystem::path& exe) {
    return exe.parent_path().parent_path() / "lib" / "splinetree" / "libspt_image_oiio.so";
}

}  // namespace spt
