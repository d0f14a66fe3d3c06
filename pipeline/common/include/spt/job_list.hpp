// Job lists of the --batch modes (`edit --batch`, `encode --batch`): one job a line, its fields
// separated by tabs so that paths may hold spaces, read whole before any job runs.
#pragma once

#include <cstddef>
#include <cstring>
#include <iostream>
#include <string>
#include <string_view>
#include <vector>

#include "spt/errors.hpp"

namespace spt {

struct ListLine {
    std::vector<std::string> fields;
    std::size_t line = 0;  // 1-based, for messages
};

// The lines of a list that hold a job: blank lines and lines starting with '#' are skipped, and
// a trailing CR (a list written on Windows) is dropped.
inline std::vector<ListLine> split_job_list(std::string_view text) {
    std::vector<ListLine> lines;
    std::size_t line_no = 0;
    while (!text.empty()) {
        const std::size_t end = text.find('\n');
        std::string_view line = text.substr(0, end);
        text = end == std::string_view::npos ? std::string_view() : text.substr(end + 1);
        ++line_no;
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        if (line.find_first_not_of(' ') == std::string_view::npos || line.front() == '#') continue;
        ListLine out;
        out.line = line_no;
        for (std::size_t start = 0;;) {
            const std::size_t tab = line.find('\t', start);
            out.fields.emplace_back(line.substr(start, tab == std::string_view::npos ? tab : tab - start));
            if (tab == std::string_view::npos) break;
            start = tab + 1;
        }
        lines.push_back(std::move(out));
    }
    return lines;
}

// A usage error about one line of list `name`: "NAME:LINE: what".
[[noreturn]] inline void bad_list_line(const std::string& name, std::size_t line, const std::string& what) {
    fail(kExitUsage, name + ":" + std::to_string(line) + ": " + what);
}

// The line a failed job prints: "TOOL: LIST:LINE: INPUT: message". Most messages start with the
// path they are about ("INPUT: ..." or "INPUT edited by ..."); the input is then named once.
inline std::string job_failure_line(const std::string& tool, const std::string& list, std::size_t line,
                                    const std::string& input, const std::string& message) {
    const bool names_input = message.starts_with(input + ": ") || message.starts_with(input + " edited by ");
    return tool + ": " + list + ":" + std::to_string(line) + ": " + (names_input ? "" : input + ": ") + message + "\n";
}

// The end of a batch of `jobs` jobs: with failures, an error carrying the first one's exit code
// ("N of M jobs failed (the first: LIST:LINE)"); otherwise "TOOL: M jobs done (LIST)" on stderr
// unless quiet.
inline void finish_batch(const std::string& tool, const std::string& list, std::size_t jobs, std::size_t failed,
                         int first_code, std::size_t first_line, bool quiet) {
    const char* noun = jobs == 1 ? " job" : " jobs";
    if (failed > 0)
        throw Error(first_code, std::to_string(failed) + " of " + std::to_string(jobs) + noun + " failed (the first: " +
                                    list + ":" + std::to_string(first_line) + ")");
    if (!quiet) std::cerr << tool << ": " << jobs << noun << " done (" << list << ")\n";
}

// --batch decides what a tool's positional arguments are, so it is looked for before parsing
// (up to a "--", after which everything is positional).
inline bool batch_requested(int argc, char** argv) {
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--") == 0) return false;
        if (std::strcmp(argv[i], "--batch") == 0 || std::strncmp(argv[i], "--batch=", 8) == 0) return true;
    }
    return false;
}

}  // namespace spt
