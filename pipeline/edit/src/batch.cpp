#include "spt/edit_batch.hpp"

#include "spt/container.hpp"
#include "spt/errors.hpp"
#include "spt/job_list.hpp"
#include "spt/staged_file.hpp"

namespace spt::edit {

std::vector<Job> parse_job_list(std::string_view text, const std::string& name) {
    std::vector<Job> jobs;
    for (ListLine& l : split_job_list(text)) {
        auto bad = [&](const std::string& what) { bad_list_line(name, l.line, what); };
        const std::vector<std::string>& fields = l.fields;
        if (fields.size() < 2)
            bad("expected INPUT<TAB>OUTPUT.spt<TAB>IMAGE (fields are separated by tabs), found one field");
        if (fields.size() > 3) bad(std::to_string(fields.size()) + " fields: expected INPUT<TAB>OUTPUT.spt<TAB>IMAGE");
        Job job{fields[0], fields[1], fields.size() == 3 ? fields[2] : std::string(), l.line};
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
    return parse_job_list(text, spt::shown_path(path));
}

}  // namespace spt::edit
