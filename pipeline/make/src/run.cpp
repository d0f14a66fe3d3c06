// Keys, the content-addressed cache, the scheduler (subprocesses and in-process steps), the
// journal and the progress display.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "spt/errors.hpp"
#include "spt/json_read.hpp"
#include "spt/make.hpp"
#include "spt/staged_file.hpp"

#ifndef SPLINETREE_VERSION
#define SPLINETREE_VERSION "0.0.0"
#endif

namespace fs = std::filesystem;
using nlohmann::json;

namespace spt::make {


void hash_images(std::vector<Image>& images) {
    for (auto& im : images) {
        try {
            im.hash = hex16(hash_file(im.path, &im.size));
        } catch (const Error& e) {
            im.error = e.what();
            im.exit_code = e.exit_code;
        }
    }
}

std::vector<bool> select_shard(const std::vector<Image>& images, int index, int count) {
    std::vector<std::pair<std::string, std::size_t>> keys;
    for (std::size_t i = 0; i < images.size(); ++i) {
        const std::string id = images[i].name + "\n" + (images[i].hash.empty() ? images[i].path : images[i].hash);
        keys.emplace_back(hex16(hash_bytes(id.data(), id.size())), i);
    }
    std::sort(keys.begin(), keys.end());
    std::vector<bool> selected(images.size(), false);
    for (std::size_t k = 0; k < keys.size(); ++k)
        if (int(k % std::size_t(count)) == index) selected[keys[k].second] = true;
    return selected;
}

namespace {

using Clock = std::chrono::steady_clock;

std::string host_name() {
    char buffer[256] = {};
    if (::gethostname(buffer, sizeof buffer - 1) != 0) return "host";
    std::string h = buffer;
    for (char& c : h)
        if (c == '/' || c == '.') c = '_';
    return h.empty() ? "host" : h;
}

void make_dirs(const fs::path& p) {
    std::error_code ec;
    fs::create_directories(p, ec);
    if (ec && !fs::is_directory(p)) fail(kExitCantCreate, p.string() + ": cannot create folder: " + ec.message());
}

}  // namespace

void write_text_atomic(const fs::path& path, const std::string& text, const std::string& tag) {
    const fs::path tmp = path.parent_path() / temp_file_name(path.filename().string(), "." + tag + ".tmp");
    {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        if (!out) fail(kExitCantCreate, tmp.string() + ": cannot create");
        out << text;
        out.flush();
        if (!out) fail(kExitIo, tmp.string() + ": write failed");
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
        const std::string why = ec.message();
        fs::remove(tmp, ec);
        fail(kExitCantCreate, path.string() + ": cannot rename into place: " + why);
    }
}

namespace {

// Copies `from` to the temporary `tmp`, then renames it to `to`; returns the rename's error (the
// temporary removed). A failing copy throws.
std::error_code copy_then_rename(const fs::path& from, const fs::path& tmp, const fs::path& to) {
    std::error_code ec;
    fs::remove(tmp, ec);
    fs::copy_file(from, tmp, fs::copy_options::overwrite_existing, ec);
    if (ec) {
        const std::string why = ec.message();
        fs::remove(tmp, ec);
        fail(kExitCantCreate, to.string() + ": cannot copy from the cache: " + why);
    }
    fs::permissions(tmp, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read | fs::perms::others_read, ec);
    fs::rename(tmp, to, ec);
    if (ec) {
        std::error_code cleanup;
        fs::remove(tmp, cleanup);
    }
    return ec;
}

// The temporary is staged in the output folder's private area, so that a killed run leaves none
// among the outputs; a destination on another filesystem (or mount), where a rename cannot reach,
// gets its temporary beside it instead.
void copy_atomic(const fs::path& from, const fs::path& to, const fs::path& tmp_dir, const std::string& tag) {
    make_dirs(to.parent_path());
    const std::string name = temp_file_name(to.filename().string(), "." + tag);
    std::error_code ec = copy_then_rename(from, tmp_dir / name, to);
    if (ec == std::errc::cross_device_link) ec = copy_then_rename(from, to.parent_path() / name, to);
    if (ec) fail(kExitCantCreate, to.string() + ": cannot rename into place: " + ec.message());
}

// A path as a stage tool's argument: one starting with '-' would be taken for an option.
std::string arg_path(const std::string& path) { return path.starts_with('-') ? "./" + path : path; }

// XXH64 of a file as it enters a key: "missing" when it cannot be read (the step then fails on it).
std::string hash_or_missing(const std::string& path) {
    try {
        return hex16(hash_file(path));
    } catch (const Error&) {
        return "missing";
    }
}

// Removes an output a failed step left from an earlier run (regular files and links only: a
// folder in the way is the user's); true when something was removed.
bool remove_stale(const fs::path& path) {
    std::error_code ec;
    const auto st = fs::symlink_status(path, ec);
    if (ec || !(fs::is_regular_file(st) || fs::is_symlink(st))) return false;
    return fs::remove(path, ec) && !ec;
}

struct Cache {
    fs::path root;     // CACHE/v1
    fs::path objects, tmp, locks;
    std::string tag;   // host.pid: names of this driver's temporary files

    fs::path object(const std::string& key, const std::string& ext) const { return objects / key.substr(0, 2) / (key + ext); }
    fs::path meta(const std::string& key) const { return objects / key.substr(0, 2) / (key + ".entry"); }

    // A valid entry: its metadata (published last) names the object's size and hash, and they match.
    bool lookup(const std::string& key, const std::string& ext, StepResult& r) const {
        std::ifstream in(meta(key), std::ios::binary);
        if (!in) return false;
        json m;
        try {
            m = parse_json(in);
            const fs::path obj = object(key, ext);
            std::uint64_t size = 0;
            const std::string hash = hex16(hash_file(obj.string(), &size));
            if (size != m.at("size").get<std::uint64_t>() || hash != m.at("hash").get<std::string>()) return false;
            r.object = obj.string();
            r.hash = hash;
            r.size = size;
            r.ms = m.value("ms", 0.0);
            r.threads = m.value("threads", 1);
            return true;
        } catch (...) {
            return false;
        }
    }
};

// Removes temporary folders left by dead drivers of this host (a killed run).
void clean_stale(const fs::path& dir, const std::string& host) {
    std::error_code ec;
    for (auto it = fs::directory_iterator(dir, ec); !ec && it != fs::directory_iterator(); it.increment(ec)) {
        const std::string name = it->path().filename().string();
        // name = HOST.PID.rest
        const auto dot1 = name.find('.');
        if (dot1 == std::string::npos || name.substr(0, dot1) != host) continue;
        const auto dot2 = name.find('.', dot1 + 1);
        const std::string pid_text = name.substr(dot1 + 1, dot2 == std::string::npos ? std::string::npos : dot2 - dot1 - 1);
        char* end = nullptr;
        const long pid = std::strtol(pid_text.c_str(), &end, 10);
        if (pid <= 0 || *end != '\0') continue;
        if (::kill(pid_t(pid), 0) == 0 || errno == EPERM) continue;  // alive
        std::error_code rm;
        fs::remove_all(it->path(), rm);
    }
}

// A string as it enters a key or a cache entry: itself when it is valid UTF-8 (JSON can hold
// it), else its bytes in hex. File names are bytes, and any may appear.
std::string json_text(const std::string& text) {
    try {
        (void)json(text).dump();
        return text;
    } catch (const json::type_error&) {
        std::string hex = "bytes:";
        for (unsigned char c : text) {
            static const char* digits = "0123456789abcdef";
            hex += digits[c >> 4];
            hex += digits[c & 15];
        }
        return hex;
    }
}

// Files an edit script reads besides the container (the sources of paste operations), resolved
// as the edit stage resolves them: against the script's folder. A script that does not parse
// reads nothing (the edit step then fails on it).
std::vector<std::string> script_sources(const std::string& script) {
    std::vector<std::string> found;
    std::ifstream in(script, std::ios::binary);
    json doc;
    try {
        doc = parse_json(in);
    } catch (...) {
        return found;
    }
    const fs::path dir = fs::path(script).parent_path();
    auto visit = [&](const json& v, auto&& self) -> void {
        if (v.is_object()) {
            const auto op = v.find("op"), from = v.find("from");
            if (op != v.end() && *op == "paste" && from != v.end() && from->is_string()) {
                fs::path source = from->get<std::string>();
                if (source.is_relative()) source = dir / source;
                found.push_back(source.lexically_normal().string());
            }
        }
        if (v.is_structured())
            for (const auto& e : v) self(e, self);
    };
    visit(doc, visit);
    return found;
}

std::string last_line(const fs::path& log) {
    std::ifstream in(log);
    std::string line, last;
    while (std::getline(in, line))
        if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
    return last;
}

// A file a key covers besides the image and the upstream results (edit scripts, pasted
// containers), with the hash the key was computed from.
struct Watched {
    std::string path, hash;
};

struct Job {
    int step = -1;
    std::string key;
    int threads = 1;
    std::vector<Watched> watched;
};

struct Done {
    int step;
    StepResult result;
};

// Starts a program with stdin from /dev/null and stdout and stderr to `out`; -1 if it cannot.
pid_t spawn(const std::vector<std::string>& argv, int out) {
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid == 0) {
        // Child: only async-signal-safe calls. Die with the driver (kill -9 of a run).
        ::prctl(PR_SET_PDEATHSIG, SIGKILL);
        if (::getppid() != parent) ::_exit(127);
        const int devnull = ::open("/dev/null", O_RDONLY);
        if (devnull >= 0) ::dup2(devnull, 0);
        ::dup2(out, 1);
        ::dup2(out, 2);
        ::execv(args[0], args.data());
        ::_exit(127);
    }
    return pid;
}

// The exit code of a spawned program (128+signal when killed).
int wait_for(pid_t pid) {
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0)
        if (errno != EINTR) return kExitIo;
    if (WIFEXITED(status)) return WEXITSTATUS(status);
    if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
    return kExitIo;
}

// Runs a program with stdout/stderr to `log`; returns the exit code.
int spawn_and_wait(const std::vector<std::string>& argv, const fs::path& log) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return kExitCantCreate;
    const pid_t pid = spawn(argv, fd);
    ::close(fd);
    return pid < 0 ? kExitIo : wait_for(pid);
}

// Runs a program with stdout and stderr into `output` (through a pipe: no file to name).
int spawn_and_capture(const std::vector<std::string>& argv, std::string& output) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) return kExitIo;
    const pid_t pid = spawn(argv, fds[1]);
    ::close(fds[1]);
    char buf[4096];
    for (;;) {
        const ssize_t n = pid < 0 ? 0 : ::read(fds[0], buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;
        if (output.size() < (1 << 16)) output.append(buf, std::size_t(n));
    }
    ::close(fds[0]);
    return pid < 0 ? kExitIo : wait_for(pid);
}

// The manifest's options for the stage tools, checked by the tools themselves (their parser,
// option names, types and ranges: `--check-options` stops after parsing) before anything runs,
// so that a typo is an invalid manifest (exit 65, also under -n) rather than a failure of every
// image. Each distinct option set is checked once, and one a tool accepted is remembered in its
// memo entry (replaced with the entry when the tool changes), so that a fully cached run starts
// no process.
std::string option_set_id(const std::vector<std::string>& args) {
    std::string text;
    for (const auto& a : args) text.append(a).push_back('\0');
    return hex16(hash_bytes(text.data(), text.size()));
}

bool options_checked(const json& memo, const std::string& tool, const std::string& id) {
    const auto entry = memo.find(tool);
    if (entry == memo.end() || !entry->is_object()) return false;
    const auto checked = entry->find("checked");
    return checked != entry->end() && checked->is_array() && std::find(checked->begin(), checked->end(), id) != checked->end();
}

void remember_options(json& memo, const std::string& tool, const std::string& id) {
    const auto entry = memo.find(tool);
    if (entry == memo.end() || !entry->is_object()) return;  // an unprobed tool: nothing to tie it to
    json& checked = (*entry)["checked"];
    if (!checked.is_array()) checked = json::array();
    checked.push_back(id);
    constexpr std::size_t kKept = 64;  // bounded: the oldest sets go first
    if (checked.size() > kKept) checked.erase(checked.begin(), checked.begin() + std::ptrdiff_t(checked.size() - kKept));
}

void check_stage_options(const Manifest& m, const Plan& plan, const std::map<Stage, Tool>& tools, json& memo) {
    std::set<std::pair<Stage, std::vector<std::string>>> seen;
    for (const Step& s : plan.steps) {
        if (s.args.empty() || !(s.stage == Stage::Encode || s.stage == Stage::Reconstruct || s.stage == Stage::Icicle))
            continue;
        if (!seen.insert({s.stage, s.args}).second) continue;
        const std::string& tool = tools.at(s.stage).path;
        const std::string id = option_set_id(s.args);
        if (options_checked(memo, tool, id)) continue;
        std::vector<std::string> argv = {tool, "--check-options", "INPUT", "-o", "OUTPUT"};
        argv.insert(argv.end(), s.args.begin(), s.args.end());
        std::string output;
        const int code = spawn_and_capture(argv, output);
        if (code == 0) {
            remember_options(memo, tool, id);
            continue;
        }
        const std::string message = output.substr(0, output.find('\n'));
        const std::string what = std::string(stage_name(s.stage)) + " options" +
                                 (s.image >= 0 ? " of " + plan.images[std::size_t(s.image)].path : std::string());
        fail(kExitData, (m.source.empty() ? std::string() : m.source + ": ") + what + ": " +
                            (message.empty() ? "refused by " + tools.at(s.stage).path : message));
    }
}

struct Progress {
    bool tty = false, quiet = false;
    int total = 0, finished = 0, to_run = 0, ran = 0, failed = 0;
    Clock::time_point start = Clock::now();
    std::string last;

    static std::string duration(double s) {
        char b[32];
        if (s < 60) std::snprintf(b, sizeof b, "%.0fs", s);
        else if (s < 3600) std::snprintf(b, sizeof b, "%dm%02ds", int(s) / 60, int(s) % 60);
        else std::snprintf(b, sizeof b, "%dh%02dm", int(s) / 3600, int(s) % 3600 / 60);
        return b;
    }
    void bar(const std::string& running) {
        if (quiet || !tty) return;
        const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
        const double rate = elapsed > 0 ? ran / elapsed : 0;
        const int left = std::max(0, to_run - ran - failed);
        const int width = 24;
        const int filled = total ? int(std::lround(double(width) * finished / total)) : width;
        std::string b = "[" + std::string(std::size_t(filled), '#') + std::string(std::size_t(width - filled), '.') + "] ";
        char text[160];
        std::snprintf(text, sizeof text, "%d/%d steps  %.2f/s  ETA %s", finished, total, rate,
                      rate > 0 ? duration(left / rate).c_str() : "?");
        b += text;
        if (failed) b += "  " + std::to_string(failed) + " failed";
        if (!running.empty()) b += "  " + running;
        if (b.size() > 110) b.resize(110);
        std::cerr << "\r\033[K" << b << std::flush;
    }
    void line(const std::string& text) {
        if (quiet) return;
        if (tty) std::cerr << "\r\033[K";
        std::cerr << text << "\n";
    }
    void error(const std::string& text) {
        if (tty && !quiet) std::cerr << "\r\033[K";
        std::cerr << text << "\n";
    }
    void finish() {
        if (tty && !quiet) std::cerr << "\r\033[K" << std::flush;
    }
};

std::string fmt_ms(double ms) {
    char b[32];
    std::snprintf(b, sizeof b, ms < 1000 ? "%.0f ms" : "%.2f s", ms < 1000 ? ms : ms / 1000);
    return b;
}

// An exclusive flock held for the run (released when the descriptor closes, also on a crash).
class OutputLock {
public:
    OutputLock() = default;
    OutputLock(const OutputLock&) = delete;
    OutputLock& operator=(const OutputLock&) = delete;
    ~OutputLock() {
        if (fd_ >= 0) ::close(fd_);
    }
    void take(const fs::path& path, bool quiet) {
        fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
        if (fd_ < 0) fail(kExitCantCreate, path.string() + ": cannot create: " + std::strerror(errno));
        if (::flock(fd_, LOCK_EX | LOCK_NB) == 0) return;
        if (!quiet)
            std::cerr << "splinetree-make: waiting for another run on " << path.parent_path().parent_path().string()
                      << " to finish\n";
        while (::flock(fd_, LOCK_EX) != 0)
            if (errno != EINTR) fail(kExitIo, path.string() + ": cannot lock: " + std::strerror(errno));
    }

private:
    int fd_ = -1;
};

}  // namespace

RunSummary run_plan(const Manifest& m, const Plan& plan, const RunOptions& o) {
    const auto t0 = Clock::now();
    RunSummary summary;
    const std::size_t n = plan.steps.size();
    summary.results.assign(n, {});
    auto& results = summary.results;

    // Tools of the stages in the plan.
    // Tools of the stages in the plan (their probes are remembered in the cache, by stat stamp).
    const fs::path tools_memo_path = fs::path(m.cache_dir) / "v1" / "tools.json";
    json memo = json::object();
    {
        std::ifstream in(tools_memo_path);
        if (in) try {
                memo = parse_json(in);
            } catch (...) {
                memo = json::object();
            }
        if (!memo.is_object()) memo = json::object();
    }
    const std::string memo_before = memo.dump();
    std::map<Stage, Tool> tools;
    std::map<std::string, Tool> by_program;
    for (const auto& s : plan.steps) {
        if (tools.count(s.stage)) continue;
        const std::string program = tool_program(s.stage);
        if (!by_program.count(program)) {
            const std::string path = find_tool(program);
            if (path.empty())
                fail(kExitNoInput, (m.source.empty() ? std::string() : m.source + ": ") + "needs " + program +
                                       " (not found beside splinetree-make nor on PATH)");
            by_program[program] = probe_tool(path, o.hash_binaries, &memo);
        }
        tools[s.stage] = by_program[program];
    }
    check_stage_options(m, plan, tools, memo);

    // The cache and the output folder's private area (journal, temporaries).
    const std::string host = host_name();
    Cache cache;
    cache.root = fs::path(m.cache_dir) / "v1";
    cache.objects = cache.root / "objects";
    cache.tmp = cache.root / "tmp";
    cache.locks = cache.root / "locks";
    cache.tag = host + "." + std::to_string(::getpid());
    const fs::path state_dir = fs::path(m.out_dir) / ".splinetree-make";
    const fs::path out_tmp = state_dir / "tmp" / cache.tag;
    const std::string shard_tag = o.shard_count > 1 ? "-shard" + std::to_string(o.shard_index) + "of" + std::to_string(o.shard_count) : "";
    const fs::path journal_path = state_dir / ("journal" + shard_tag + ".log");
    // One driver at a time per output folder (and shard): a second one waits, then finds the
    // first one's results in the cache. Without it both wrote one journal and the later one
    // reported an interrupted run while the first was still going.
    OutputLock out_lock;
    if (!o.dry_run) {
        make_dirs(state_dir);
        out_lock.take(state_dir / ("lock" + shard_tag), o.quiet);
        make_dirs(cache.objects);
        make_dirs(cache.tmp);
        make_dirs(cache.locks);
        make_dirs(out_tmp);
        clean_stale(cache.tmp, host);
        clean_stale(state_dir / "tmp", host);
        make_dirs(out_tmp);
        if (memo.dump() != memo_before) write_text_atomic(tools_memo_path, memo.dump(1) + "\n", cache.tag);
    }

    Progress progress;
    progress.tty = o.progress_tty;
    progress.quiet = o.quiet;
    progress.total = int(n);

    // The journal of the previous run: did it stop half-way?
    std::ofstream journal;
    if (!o.dry_run) {
        std::ifstream old(journal_path);
        std::string line, first;
        int done_before = 0;
        bool ended = true, any = false;
        while (std::getline(old, line)) {
            any = true;
            if (line.rfind("begin ", 0) == 0) {
                ended = false;
                done_before = 0;
                first = line;
            } else if (line.rfind("done ", 0) == 0) {
                ++done_before;
            } else if (line.rfind("end ", 0) == 0) {
                ended = true;
            }
        }
        if (any && !ended)
            progress.line("splinetree-make: resuming an interrupted run (" + std::to_string(done_before) +
                          " steps had finished; their results come from the cache)");
        write_text_atomic(journal_path, "begin pid " + std::to_string(::getpid()) + " steps " + std::to_string(n) + "\n", cache.tag);
        journal.open(journal_path, std::ios::app);
    }
    auto log_journal = [&](const std::string& text) {
        if (!journal) return;
        journal << text << "\n";
        journal.flush();
    };

    auto step_label = [&](int i) {
        const Step& s = plan.steps[std::size_t(i)];
        return std::string(stage_name(s.stage)) + " " + plan.images[std::size_t(s.image)].path;
    };

    // Key of a step whose inputs are all known; the files it covers besides the image and the
    // upstream results go to watched[i], to be checked again once the step has run.
    std::vector<std::vector<Watched>> watched(n);
    auto key_of = [&](int i) {
        const Step& s = plan.steps[std::size_t(i)];
        const Image& im = plan.images[std::size_t(s.image)];
        json k;
        k["stage"] = stage_name(s.stage);
        k["tool"] = tools.at(s.stage).identity;
        if (!tools.at(s.stage).container.empty()) k["container"] = tools.at(s.stage).container;
        k["params"] = s.args;
        json inputs = json::array();
        if (s.uses_image) inputs.push_back(im.hash);
        for (int d : s.deps) inputs.push_back(results[std::size_t(d)].hash);
        json scripts = json::array();
        std::vector<Watched>& files = watched[std::size_t(i)];
        files.clear();
        auto cover = [&](const std::string& f) {
            files.push_back({f, hash_or_missing(f)});
            inputs.push_back(files.back().hash);
        };
        for (const auto& f : s.extra_files) {
            cover(f);
            scripts.push_back(json_text(fs::path(f).filename().string()));
            // A paste reads another container: its bytes are an input of the step too (the
            // script's bytes, already in, name it; paths stay out of keys).
            for (const auto& source : script_sources(f)) cover(source);
        }
        k["inputs"] = inputs;
        if (s.stage == Stage::Encode) k["name"] = json_text(fs::path(im.path).filename().string());
        if (!scripts.empty()) k["scripts"] = scripts;
        k["ext"] = s.ext;
        const std::string text = k.dump();
        return hex16(hash_bytes(text.data(), text.size()));
    };

    // Publishing a result: copy into the output folder unless the same bytes are there already.
    auto publish = [&](int i) {
        const Step& s = plan.steps[std::size_t(i)];
        for (const auto& p : s.publish) {
            std::error_code ec;
            if (fs::exists(p.path, ec)) {
                try {
                    std::uint64_t size = 0;
                    const std::string h = hex16(hash_file(p.path, &size));
                    if (size == results[std::size_t(i)].size && h == results[std::size_t(i)].hash) continue;
                } catch (const Error&) {
                }
            }
            copy_atomic(results[std::size_t(i)].object, p.path, out_tmp, cache.tag);
            ++summary.published;
        }
    };

    // ---- dry run: what would run -------------------------------------------------------------
    if (o.dry_run) {
        int would = 0, fresh = 0, publish_count = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const Step& s = plan.steps[i];
            const Image& im = plan.images[std::size_t(s.image)];
            bool known = im.error.empty() || !s.uses_image;
            for (int d : s.deps) known = known && results[std::size_t(d)].state == StepResult::Cached;
            if (!im.error.empty() && s.stage == Stage::Encode) {
                std::cout << "would fail: " << step_label(int(i)) << ": " << im.error << "\n";
                ++would;
                continue;
            }
            if (known) {
                const std::string key = key_of(int(i));
                if (cache.lookup(key, s.ext, results[i])) {
                    results[i].state = StepResult::Cached;
                    ++fresh;
                    for (const auto& p : s.publish) {
                        std::error_code ec;
                        bool same = false;
                        if (fs::exists(p.path, ec)) {
                            try {
                                std::uint64_t size = 0;
                                same = hex16(hash_file(p.path, &size)) == results[i].hash && size == results[i].size;
                            } catch (const Error&) {
                            }
                        }
                        if (!same) {
                            std::cout << "would update: " << p.path << " (cached " << stage_name(s.stage) << ")\n";
                            ++publish_count;
                        }
                    }
                    continue;
                }
                std::cout << "would run: " << step_label(int(i)) << " (key " << key << ")\n";
            } else {
                std::cout << "would run: " << step_label(int(i)) << " (after its inputs)\n";
            }
            ++would;
        }
        std::cout << "splinetree-make: " << would << " step" << (would == 1 ? "" : "s") << " would run, " << fresh
                  << " up to date, " << publish_count << " output" << (publish_count == 1 ? "" : "s") << " to update\n";
        summary.ran = would;
        summary.cached = fresh;
        return summary;
    }

    // ---- the scheduler -----------------------------------------------------------------------
    std::mutex mutex;
    std::condition_variable cv;
    std::deque<Done> done_queue;
    std::vector<std::thread> threads(n);
    std::atomic<int> sequence{0};

    auto run_job = [&](Job job) {
        const Step& s = plan.steps[std::size_t(job.step)];
        const Image& im = plan.images[std::size_t(s.image)];
        StepResult r;
        r.key = job.key;
        r.threads = job.threads;
        const fs::path lock_path = cache.locks / (job.key + ".lock");
        const int lock_fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
        if (lock_fd >= 0)
            while (::flock(lock_fd, LOCK_EX) != 0 && errno == EINTR) {
            }
        const fs::path job_dir = cache.tmp / (cache.tag + "." + std::to_string(sequence++));
        try {
            if (cache.lookup(job.key, s.ext, r)) {  // another driver made it while we waited
                r.state = StepResult::Cached;
            } else {
                make_dirs(job_dir);
                const fs::path out = job_dir / ("result" + s.ext);
                const auto start = Clock::now();
                {
                    std::vector<std::string> argv{tools.at(s.stage).path};
                    if (s.uses_image) argv.push_back(arg_path(im.path));
                    for (int d : s.deps) argv.push_back(arg_path(results[std::size_t(d)].object));
                    for (const auto& f : s.extra_files) argv.push_back(arg_path(f));
                    argv.insert(argv.end(), {"-o", arg_path(out.string())});
                    argv.insert(argv.end(), s.args.begin(), s.args.end());
                    argv.push_back("-q");
                    if (is_threaded(s.stage)) argv.insert(argv.end(), {"-j", std::to_string(job.threads)});
                    const fs::path log = job_dir / "log";
                    const int code = spawn_and_wait(argv, log);
                    if (code != 0) {
                        std::string why = last_line(log);
                        if (code == 127 && why.empty()) why = "cannot run " + argv[0];
                        if (code > 128) why = "killed by signal " + std::to_string(code - 128) + (why.empty() ? "" : ": " + why);
                        fail(code > 128 || code == 127 ? kExitIo : code, why.empty() ? "exit code " + std::to_string(code) : why);
                    }
                }
                r.ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
                if (!fs::exists(out)) fail(kExitIo, "no output was written");
                // The key holds the image's hash from the start of the run; a result made from
                // other bytes (the file was replaced meanwhile) must not be cached under it.
                if (s.uses_image && hex16(hash_file(im.path)) != im.hash)
                    fail(kExitIo, im.path + ": changed while the run was reading it; run again");
                // So must the scripts and pasted containers: the tool read them after the key
                // was computed from their bytes.
                for (const auto& f : job.watched)
                    if (hash_or_missing(f.path) != f.hash)
                        fail(kExitIo, f.path + ": changed while the run was reading it; run again");
                r.hash = hex16(hash_file(out.string(), &r.size));
                // Publish into the cache: the object first, then its metadata (the commit point).
                const fs::path obj = cache.object(job.key, s.ext);
                make_dirs(obj.parent_path());
                std::error_code ec;
                fs::rename(out, obj, ec);
                if (ec) fail(kExitCantCreate, obj.string() + ": cannot publish into the cache: " + ec.message());
                json meta{{"key", job.key}, {"stage", stage_name(s.stage)}, {"name", json_text(im.name)}, {"size", r.size},
                          {"hash", r.hash}, {"ms", std::round(r.ms * 10) / 10}, {"threads", job.threads}};
                write_text_atomic(cache.meta(job.key), meta.dump() + "\n", cache.tag);
                r.object = obj.string();
                r.state = StepResult::Ran;
            }
        } catch (const Error& e) {
            r.state = StepResult::Failed;
            r.exit_code = e.exit_code;
            r.error = e.what();
        } catch (const std::exception& e) {
            r.state = StepResult::Failed;
            r.exit_code = kExitIo;
            r.error = e.what();
        }
        std::error_code ec;
        fs::remove_all(job_dir, ec);
        if (lock_fd >= 0) ::close(lock_fd);  // releases the lock
        {
            std::lock_guard<std::mutex> lock(mutex);
            done_queue.push_back({job.step, std::move(r)});
        }
        cv.notify_one();
    };

    const int slots = std::max(1, o.jobs);
    int free_slots = slots;
    std::vector<int> slots_of(n, 0);
    std::vector<bool> started(n, false);
    // Ready: keys known, not cached. Highest priority first, ties in plan order (deterministic).
    std::set<std::pair<int, int>> ready;  // (-priority, step)
    std::set<int> running_steps;
    std::map<int, std::string> keys;
    bool stop = false;
    int running = 0;
    std::vector<std::string> failures;
    // Dependency counts and dependents: a step is resolved once, when its last input settles.
    std::vector<int> waiting_on(n, 0);
    std::vector<std::vector<int>> dependents(n);
    for (std::size_t i = 0; i < n; ++i)
        for (int d : plan.steps[i].deps) {
            ++waiting_on[i];
            dependents[std::size_t(d)].push_back(int(i));
        }
    std::vector<int> worklist;

    auto settle = [&](int i) {  // a step became Cached / Ran / Failed / Skipped
        ++progress.finished;
        const StepResult& r = results[std::size_t(i)];
        if (r.state == StepResult::Cached) ++summary.cached;
        if (r.state == StepResult::Ran) ++summary.ran;
        if (r.state == StepResult::Skipped) ++summary.skipped;
        if (r.state == StepResult::Failed) ++summary.failed;
        for (int c : dependents[std::size_t(i)])
            if (--waiting_on[std::size_t(c)] == 0) worklist.push_back(c);
    };

    // Resolves a step whose inputs have all settled: skipped, cached (published), or ready.
    auto resolve = [&](std::size_t i) {
        const Step& s = plan.steps[i];
        const Image& im = plan.images[std::size_t(s.image)];
        bool upstream_failed = false;
        for (int d : s.deps) {
            const auto st = results[std::size_t(d)].state;
            if (st != StepResult::Cached && st != StepResult::Ran) upstream_failed = true;
        }
        if (s.uses_image && !im.error.empty()) {
            if (s.stage == Stage::Encode) {
                results[i].state = StepResult::Failed;
                results[i].exit_code = im.exit_code;
                results[i].error = im.error;
                failures.push_back(im.error);  // the reader's message names the file (no step ran)
                progress.error("splinetree-make: " + failures.back());
                log_journal("fail " + std::string(stage_name(s.stage)) + " " + im.path);
                if (!o.keep_going) stop = true;
            } else {
                results[i].state = StepResult::Skipped;
            }
            settle(int(i));
            return;
        }
        if (upstream_failed) {
            results[i].state = StepResult::Skipped;
            settle(int(i));
            return;
        }
        const std::string key = key_of(int(i));
        results[i].key = key;
        if (cache.lookup(key, s.ext, results[i])) {
            results[i].state = StepResult::Cached;
            try {
                publish(int(i));
            } catch (const Error& e) {
                results[i].state = StepResult::Failed;
                results[i].exit_code = e.exit_code;
                results[i].error = e.what();
                failures.push_back(im.path + ": " + e.what());
                progress.error("splinetree-make: " + failures.back());
            }
            settle(int(i));
        } else {
            keys[int(i)] = key;
            ready.insert({-s.priority, int(i)});
            ++progress.to_run;
        }
    };
    auto advance = [&]() {
        while (!worklist.empty()) {
            const int i = worklist.back();
            worklist.pop_back();
            resolve(std::size_t(i));
        }
    };
    for (std::size_t i = n; i-- > 0;)
        if (waiting_on[i] == 0) worklist.push_back(int(i));

    auto running_label = [&]() {
        std::string text;
        int count = 0;
        for (int i : running_steps)
            if (count++ < 2)
                text += (text.empty() ? "" : ", ") + std::string(stage_name(plan.steps[std::size_t(i)].stage)) + " " +
                        plan.images[std::size_t(plan.steps[std::size_t(i)].image)].name;
        if (count > 2) text += ", ...";
        return text;
    };

    advance();
    progress.bar("");
    while (true) {
        // Dispatch: spare threads go to the stage tools' own -j (per-node parallelism) when there
        // are fewer runnable steps than workers.
        while (!stop && free_slots > 0 && !ready.empty()) {
            const int i = ready.begin()->second;
            ready.erase(ready.begin());
            running_steps.insert(i);
            const Step& s = plan.steps[std::size_t(i)];
            int give = 1;
            if (is_threaded(s.stage)) give = std::max(1, free_slots / int(ready.size() + 1));
            free_slots -= give;
            slots_of[std::size_t(i)] = give;
            started[std::size_t(i)] = true;
            ++running;
            log_journal("start " + std::string(stage_name(s.stage)) + " " + plan.images[std::size_t(s.image)].path + " " + keys[i]);
            threads[std::size_t(i)] = std::thread(run_job, Job{i, keys[i], give, watched[std::size_t(i)]});
        }
        if (running == 0) break;
        progress.bar(running_label());
        Done d;
        {
            std::unique_lock<std::mutex> lock(mutex);
            cv.wait(lock, [&] { return !done_queue.empty(); });
            d = std::move(done_queue.front());
            done_queue.pop_front();
        }
        threads[std::size_t(d.step)].join();
        running_steps.erase(d.step);
        --running;
        free_slots += slots_of[std::size_t(d.step)];
        const Step& s = plan.steps[std::size_t(d.step)];
        const Image& im = plan.images[std::size_t(s.image)];
        results[std::size_t(d.step)] = std::move(d.result);
        StepResult& r = results[std::size_t(d.step)];
        if (r.state == StepResult::Failed) {
            failures.push_back(im.path + ": " + stage_name(s.stage) + " failed (exit " + std::to_string(r.exit_code) + "): " + r.error);
            progress.error("splinetree-make: " + failures.back());
            log_journal("fail " + std::string(stage_name(s.stage)) + " " + im.path + " " + r.key);
            if (!o.keep_going) stop = true;
        } else {
            try {
                publish(d.step);
            } catch (const Error& e) {
                r.state = StepResult::Failed;
                r.exit_code = e.exit_code;
                r.error = e.what();
                failures.push_back(im.path + ": " + e.what());
                progress.error("splinetree-make: " + failures.back());
            }
            if (r.state == StepResult::Ran) {
                ++progress.ran;
                log_journal("done " + std::string(stage_name(s.stage)) + " " + im.path + " " + r.key);
                if (!progress.tty)
                    progress.line("splinetree-make: [" + std::to_string(progress.finished + 1) + "/" + std::to_string(n) + "] " +
                                  stage_name(s.stage) + " " + im.path + " (" + fmt_ms(r.ms) +
                                  (r.threads > 1 ? ", " + std::to_string(r.threads) + " threads" : "") + ")");
            }
        }
        if (r.state == StepResult::Failed) ++progress.failed;
        settle(d.step);
        if (!stop) advance();
        progress.bar(running_label());
    }
    progress.finish();

    // Outputs of the failed steps and of those they left undone were made by an earlier run from
    // other inputs or parameters (the current ones' would have been cached and published): they
    // are removed, so that no output contradicts its input. Steps never started (--stop) keep theirs.
    for (std::size_t i = 0; i < n; ++i) {
        if (results[i].state != StepResult::Failed && results[i].state != StepResult::Skipped) continue;
        std::vector<fs::path> stale;
        for (const auto& p : plan.steps[i].publish) stale.emplace_back(p.path);
        const Step& s = plan.steps[i];
        if (s.stage == Stage::Metrics) {  // the report's thumbnails of that image
            const std::string& name = plan.images[std::size_t(s.image)].name;
            stale.push_back(report_thumbnail(m, name, "input"));
            stale.push_back(report_thumbnail(m, name, "rebuilt"));
        }
        for (const auto& p : stale)
            if (remove_stale(p)) summary.removed.push_back(p.string());
    }

    // Steps never started (stopped early) count as skipped.
    for (std::size_t i = 0; i < n; ++i)
        if (results[i].state == StepResult::Pending) {
            results[i].state = StepResult::Skipped;
            ++summary.skipped;
        }
    std::vector<bool> image_failed(plan.images.size(), false);
    for (std::size_t i = 0; i < n; ++i)
        if (results[i].state == StepResult::Failed || results[i].state == StepResult::Skipped)
            image_failed[std::size_t(plan.steps[i].image)] = true;
    summary.failed_images = int(std::count(image_failed.begin(), image_failed.end(), true));
    // Exit code: that of the first failure in plan order.
    for (std::size_t i = 0; i < n && summary.exit_code == 0; ++i)
        if (results[i].state == StepResult::Failed) summary.exit_code = results[i].exit_code ? results[i].exit_code : kExitIo;
    if (summary.exit_code == 0 && summary.skipped) summary.exit_code = kExitIo;
    summary.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    summary.failures = failures;
    log_journal(std::string("end ") + (summary.exit_code == 0 ? "ok" : "failed"));
    std::error_code ec;
    fs::remove_all(out_tmp, ec);
    return summary;
}

}  // namespace spt::make
