#include "spt/edit_batch.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "spt/container.hpp"
#include "spt/errors.hpp"
#include "spt/job_list.hpp"
#include "spt/staged_file.hpp"

namespace spt::edit {

bool names_an_image(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    static const char* const kImages[] = {".png", ".tif", ".tiff", ".jpg", ".jpeg", ".exr", ".pnm", ".pgm", ".ppm",
                                          ".pbm", ".bmp", ".webp", ".gif", ".jp2", ".j2k", ".hdr", ".tga", ".dpx", ".sgi"};
    return std::any_of(std::begin(kImages), std::end(kImages), [&](const char* e) { return ext == e; });
}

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
        if (names_an_image(job.output))
            bad(job.output + ": OUTPUT.spt names an image (to render only, leave it empty: INPUT<TAB><TAB>IMAGE)");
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
