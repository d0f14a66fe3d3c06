#include "spt/edit_batch.hpp"

#include "spt/container.hpp"
#include "spt/errors.hpp"
#include "spt/staged_file.hpp"

namespace spt::edit {

std::vector<Job> parse_job_list(std::string_view text, const std::string& name) {
    std::vector<Job> jobs;
    std::size_t line_no = 0;
    while (!text.empty()) {
        const std::size_t end = text.find('\n');
        std::string_view line = text.substr(0, end);
        text = end == std::string_view::npos ? std::string_view() : text.substr(end + 1);
        ++line_no;
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);  // lists written on Windows
        if (line.find_first_not_of(' ') == std::string_view::npos || line.front() == '#') continue;

        auto bad = [&](const std::string& what) {
            fail(kExitUsage, name + ":" + std::to_string(line_no) + ": " + what);
        };
        std::vector<std::string> fields;
        for (std::size_t start = 0;;) {
            const std::size_t tab = line.find('\t', start);
            fields.emplace_back(line.substr(start, tab == std::string_view::npos ? tab : tab - start));
            if (tab == std::string_view::npos) break;
            start = tab + 1;
        }
        if (fields.size() < 2)
            bad("expected INPUT<TAB>OUTPUT.spt<TAB>IMAGE (fields are separated by tabs), found one field");
        if (fields.size() > 3) bad(std::to_string(fields.size()) + " fields: expected INPUT<TAB>OUTPUT.spt<TAB>IMAGE");
        Job job{fields[0], fields[1], fields.size() == 3 ? fields[2] : std::string(), line_no};
        if (job.input.empty()) bad("empty INPUT");
        if (job.output.empty() && job.image.empty()) bad("nothing to write: give OUTPUT.spt, IMAGE or both");
        // One process runs many jobs: stdin and stdout cannot belong to one of them.
        for (const std::string* f : {&job.input, &job.output, &job.image})
            if (*f == "-") bad("'-' (stdin or stdout) cannot be a path of a job");
        if (!job.output.empty() && !job.image.empty() && clearly_same_file(job.output, job.image))
            bad("OUTPUT.spt and IMAGE are the same file");
        jobs.push_back(std::move(job));
    }
    return jobs;
}

std::vector<Job> read_job_list(const std::string& path) {
    const std::vector<std::uint8_t> bytes = read_file_bytes(path);
    const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    return parse_job_list(text, path == "-" ? "<stdin>" : path);
}

}  // namespace spt::edit
