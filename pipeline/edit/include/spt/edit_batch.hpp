// Job lists of `splinetree edit --batch` (docs/edit.md, "Batch mode"): one job a line,
// INPUT<TAB>OUTPUT.spt<TAB>IMAGE, so that one process pays the image module's load once.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace spt::edit {

struct Job {
    std::string input;
    std::string output;  // edited container, or empty
    std::string image;   // rendered image, or empty (not both empty)
    std::size_t line = 0;  // 1-based, for messages
};

// An image file name by its extension (.png, .tif, .exr, ...): what an OUTPUT.spt must not be.
bool names_an_image(const std::string& path);

// Parses a whole list before any job runs. Tabs separate the fields (paths may hold spaces);
// the IMAGE field may be left off; blank lines and lines starting with '#' are skipped; a
// trailing CR is dropped. Throws spt::Error(kExitUsage) "NAME:LINE: what is wrong".
std::vector<Job> parse_job_list(std::string_view text, const std::string& name);

// The list from a file or "-" (stdin): kExitNoInput when it cannot be opened.
std::vector<Job> read_job_list(const std::string& path);

}  // namespace spt::edit
