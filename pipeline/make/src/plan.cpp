// The DAG of steps per image, and the stage tools (lookup and identity).
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>

#include "spt/errors.hpp"
#include "spt/image_module.hpp"
#include "spt/make.hpp"

namespace fs = std::filesystem;

namespace spt::make {

const char* stage_name(Stage s) {
    switch (s) {
        case Stage::Encode: return "encode";
        case Stage::Edit: return "edit";
        case Stage::Reconstruct: return "reconstruct";
        case Stage::Icicle: return "icicle";
        case Stage::Metrics: return "metrics";
    }
    return "?";
}

bool is_threaded(Stage s) { return s == Stage::Encode || s == Stage::Edit || s == Stage::Reconstruct || s == Stage::Icicle; }

std::string tool_program(Stage s) {
    return is_threaded(s) ? std::string("splinetree-") + stage_name(s) : std::string("splinetree-make-metrics");
}

fs::path report_path(const Manifest& m) {
    const fs::path r(m.report);
    return r.is_absolute() ? r : fs::path(m.out_dir) / r;
}

fs::path report_json_path(const Manifest& m) {
    fs::path j = report_path(m);
    j.replace_extension(".json");
    return j;
}

fs::path report_files_dir(const Manifest& m) {
    const fs::path r = report_path(m);
    return r.parent_path() / (r.stem().string() + "_files");
}

fs::path report_thumbnail(const Manifest& m, const std::string& name, const std::string& kind) {
    return report_files_dir(m) / (name + "." + kind + ".png");
}

int Plan::encode_of(int image) const {
    for (std::size_t i = 0; i < steps.size(); ++i)
        if (steps[i].image == image && steps[i].stage == Stage::Encode) return int(i);
    return -1;
}

Plan build_plan(const Manifest& m, std::vector<Image> images, const std::vector<bool>& selected) {
    Plan plan;
    plan.images = std::move(images);
    const std::size_t n = plan.images.size();
    plan.final_container.assign(n, -1);
    plan.rebuilt.assign(n, -1);
    plan.icicle.assign(n, -1);
    plan.metrics.assign(n, -1);
    const fs::path out(m.out_dir);
    const bool report = !m.report.empty();
    const fs::path files = report_files_dir(m);
    auto add = [&](Step s) {
        plan.steps.push_back(std::move(s));
        return int(plan.steps.size()) - 1;
    };
    for (std::size_t i = 0; i < n; ++i) {
        if (!selected[i]) continue;
        const Image& im = plan.images[i];
        Step enc{Stage::Encode, int(i), {}, true, {}, options_to_args(im.encode, im.path), ".spt", {}, 0};
        // Larger inputs first (longest job first shortens the run); ties keep input order.
        enc.priority = int(std::min<std::uint64_t>(im.size / 1024, 1u << 30));
        int container = add(enc);
        if (!m.edits.empty()) {
            Step ed{Stage::Edit, int(i), {container}, false, m.edits, {}, ".spt", {}, (1 << 30) + 1};
            container = add(ed);
        }
        plan.final_container[i] = container;
        if (m.containers) plan.steps[std::size_t(container)].publish.push_back({(out / (im.name + ".spt")).string()});
        if (m.rebuilt || report) {
            Step rc{Stage::Reconstruct, int(i), {container}, false, {}, options_to_args(m.reconstruct, "reconstruct"),
                    ".png", {}, (1 << 30) + 2};
            if (m.rebuilt) rc.publish.push_back({(out / (im.name + ".rebuilt.png")).string()});
            plan.rebuilt[i] = add(rc);
        }
        if (m.icicles || report) {
            if (m.icicles || !find_tool("splinetree-icicle").empty()) {
                Step ic{Stage::Icicle, int(i), {container}, false, {}, options_to_args(m.icicle, "icicle"), ".png", {},
                        (1 << 30) + 2};
                if (m.icicles) ic.publish.push_back({(out / (im.name + ".icicle.png")).string()});
                else ic.publish.push_back({(files / (im.name + ".icicle.png")).string()});
                plan.icicle[i] = add(ic);
            }
        }
        if (report) {
            Step me{Stage::Metrics, int(i), {plan.rebuilt[i]}, true, {}, {"--thumbnail-size", "160"}, ".json", {}, (1 << 30) + 3};
            plan.metrics[i] = add(me);
        }
    }
    return plan;
}

std::string find_tool(const std::string& program) {
    std::error_code ec;
    const auto self = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
        const auto beside = self.parent_path() / program;
        if (::access(beside.c_str(), X_OK) == 0) return beside.string();
    }
    const char* path = std::getenv("PATH");
    std::string p = path ? path : "";
    std::size_t start = 0;
    while (start <= p.size()) {
        std::size_t end = p.find(':', start);
        if (end == std::string::npos) end = p.size();
        const std::string dir = p.substr(start, end - start);
        if (!dir.empty()) {
            const auto candidate = fs::path(dir) / program;
            if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
        }
        start = end + 1;
    }
    return "";
}

namespace {

// Device, inode, size and mtime of a file ("" when it cannot be read): unchanged stamp, unchanged
// file, for the memo of tool probes.
std::string file_stamp(const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) return "";
    return std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino) + ":" + std::to_string(st.st_size) + ":" +
           std::to_string(st.st_mtim.tv_sec) + "." + std::to_string(st.st_mtim.tv_nsec);
}

// A memo entry as probe_tool writes it: anything else (an older layout, a hand edit, a torn
// write that still parses) is a miss, and the tool is probed again.
bool memo_entry_valid(const nlohmann::json& e, bool hash_binary) {
    if (!e.is_object()) return false;
    auto text = [&](const char* field, bool required) {
        const auto it = e.find(field);
        return it == e.end() ? !required : it->is_string();
    };
    return text("stamp", true) && text("version", true) && text("container", false) && text("binary", hash_binary) &&
           text("module", false);
}

}  // namespace

Tool probe_tool(const std::string& path, bool hash_binary, nlohmann::json* memo) {
    Tool t;
    t.path = path;
    // The image module does all of a stage's decoding and encoding of images: a rebuilt module
    // is a rebuilt tool, so its bytes are part of the identity too (when it is where the tool
    // loads it from).
    std::error_code ec;
    const fs::path real = fs::canonical(path, ec);
    const std::string module = ec ? std::string() : image_module_path(real).string();
    const std::string module_stamp = module.empty() ? "" : file_stamp(module);
    std::string stamp = file_stamp(path);
    if (!stamp.empty()) stamp += " module " + module_stamp;
    auto identity = [&](const std::string& binary, const std::string& module_hash) {
        t.identity = t.version;
        if (!hash_binary) return;
        t.identity += " binary:" + binary;
        if (!module_hash.empty()) t.identity += " module:" + module_hash;
    };
    if (memo && !stamp.empty() && memo->contains(path)) {
        const auto& e = (*memo)[path];
        if (memo_entry_valid(e, hash_binary) && e["stamp"] == stamp) {
            t.version = e["version"].get<std::string>();
            t.container = e.value("container", "");
            identity(e.value("binary", ""), e.value("module", ""));
            return t;
        }
    }
    std::string quoted = "'";
    for (char c : path) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
    const std::string command = quoted + "' --version 2>/dev/null";
    FILE* pipe = ::popen(command.c_str(), "r");
    if (!pipe) fail(kExitIo, path + ": cannot run --version");
    std::array<char, 512> buffer{};
    std::string out;
    while (std::fgets(buffer.data(), int(buffer.size()), pipe)) out += buffer.data();
    const int status = ::pclose(pipe);
    if (status != 0 || out.empty()) fail(kExitIo, path + ": --version failed");
    t.version = out.substr(0, out.find('\n'));
    const auto w = t.version.find("writes ");
    if (w != std::string::npos) {
        std::size_t e = w + 7;
        while (e < t.version.size() && (std::isdigit(static_cast<unsigned char>(t.version[e])) || t.version[e] == '.')) ++e;
        t.container = t.version.substr(w + 7, e - w - 7);
    }
    const std::string binary = hash_binary ? hex16(hash_file(path)) : "";
    const std::string module_hash = hash_binary && !module_stamp.empty() ? hex16(hash_file(module)) : "";
    identity(binary, module_hash);
    if (memo && !stamp.empty()) {
        nlohmann::json e{{"stamp", stamp}, {"version", t.version}, {"container", t.container}};
        if (hash_binary) e["binary"] = binary;
        if (!module_hash.empty()) e["module"] = module_hash;
        (*memo)[path] = e;
    }
    return t;
}

}  // namespace spt::make
