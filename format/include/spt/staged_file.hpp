// A file written completely under a temporary name beside its target, not yet in place. The
// atomic writers are "stage, then commit"; a job that writes several files (edit --batch)
// stages them all and commits only when every one was written, so a failing job leaves none.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <string>
#include <system_error>
#include <vector>

#include "spt/errors.hpp"

namespace spt {

// Whether writes are made durable (file and folder fsynced): yes unless SPLINETREE_FSYNC=0
// (scratch outputs, slow virtual disks).
inline bool durable_writes() {
    const char* env = std::getenv("SPLINETREE_FSYNC");
    return env == nullptr || std::string(env) != "0";
}

struct StagedFile {
    std::string temp;    // the complete file, in the target's folder (so the rename is atomic)
    std::string target;  // the output path with symbolic links followed
    std::string folder;  // non-empty: fsync it after the rename (durable writes)
    bool through = false;  // the target is a device or a FIFO: copied into, never replaced
};

// Where a write to `path` lands. Symbolic links are followed, so that the rename replaces the
// file a link points to, not the link. An existing target that is not a regular file or a
// folder (/dev/null, a named pipe) is written through: renaming over it would replace the
// device with a plain file. Its temporary then goes to the system's temp folder.
struct OutputPlace {
    std::filesystem::path target, temp_folder;
    bool through = false;
};

inline OutputPlace output_place(const std::string& path) {
    namespace fs = std::filesystem;
    fs::path p(path);
    for (int hops = 0;; ++hops) {
        std::error_code ec;
        if (!fs::is_symlink(fs::symlink_status(p, ec)) || ec) break;
        if (hops == 40) fail(kExitCantCreate, path + ": too many levels of symbolic links");
        const fs::path next = fs::read_symlink(p, ec);
        if (ec) fail(kExitCantCreate, path + ": cannot read the symbolic link: " + ec.message());
        p = next.is_absolute() ? next : p.parent_path() / next;
    }
    std::error_code ec;
    const fs::file_status st = fs::status(p, ec);
    OutputPlace place{p, p.has_parent_path() ? p.parent_path() : fs::path("."), false};
    if (!ec && fs::exists(st) && !fs::is_regular_file(st) && !fs::is_directory(st)) {
        place.through = true;
        place.temp_folder = fs::temp_directory_path(ec);
        if (ec) place.temp_folder = "/tmp";
    }
    return place;
}

// The name of a temporary beside `name`: "." + name + suffix, with name shortened (and a hash of
// it added) when the whole would pass NAME_MAX, 255 bytes: a valid long name must not fail
// because of its temporary's. Temporaries are never looked up by name, so any stable-enough
// distinct name will do.
// (Appended piecewise: chained concatenation trips a false GCC 12 -Wrestrict.)
inline std::string temp_file_name(const std::string& name, const std::string& suffix) {
    constexpr std::size_t kNameMax = 255;
    std::string out = ".";
    if (1 + name.size() + suffix.size() <= kNameMax) {
        out += name;
    } else {
        char hash[20];
        std::snprintf(hash, sizeof hash, "-%016zx", std::hash<std::string>{}(name));
        out.append(name, 0, kNameMax - std::min(kNameMax, 1 + suffix.size() + 17));
        out += hash;
    }
    out += suffix;
    return out;
}

// A suffix no other temporary of this machine's live processes has: the process id and a
// counter, so that two jobs of one process writing the same target (edit --batch) never share
// a temporary.
inline std::string unique_temp_suffix() {
    static std::atomic<unsigned long> counter{0};
    std::string out = ".";
    out += std::to_string(::getpid());
    out += ".";
    out += std::to_string(counter.fetch_add(1, std::memory_order_relaxed));
    return out;
}

// Same file (hard links included), or the same path where they do not exist yet. When a path
// cannot be resolved (an unreadable folder), the answer is `unsure`: true where a false "same"
// only costs caution (may a later job read what this one writes?), false where it would refuse
// a valid command.
inline bool same_file(const std::string& a, const std::string& b, bool unsure = true) {
    namespace fs = std::filesystem;
    std::error_code ea, eb, ee;
    const fs::path ca = fs::weakly_canonical(fs::absolute(a, ea), ea);
    const fs::path cb = fs::weakly_canonical(fs::absolute(b, eb), eb);
    if (ea || eb) return unsure;
    return ca == cb || fs::equivalent(a, b, ee);
}

// For refusing two paths of one command that name one file: sure answers only, and never for a
// device or FIFO (both outputs to /dev/null is fine).
inline bool clearly_same_file(const std::string& a, const std::string& b) {
    namespace fs = std::filesystem;
    for (const std::string* p : {&a, &b}) {
        std::error_code ec;
        const fs::file_status st = fs::status(*p, ec);
        if (!ec && fs::exists(st) && !fs::is_regular_file(st)) return false;
    }
    return same_file(a, b, false);
}

// Writes all `size` bytes to fd (retrying short and interrupted writes); false on an error.
inline bool write_all(int fd, const void* data, std::size_t size) {
    const char* p = static_cast<const char*>(data);
    for (std::size_t done = 0; done < size;) {
        const ssize_t n = ::write(fd, p + done, size - done);
        if (n < 0) {
            if (errno == EINTR) continue;
            return false;
        }
        done += static_cast<std::size_t>(n);
    }
    return true;
}

// Copies the staged temporary into a device or FIFO target, then removes it.
inline void write_through(const StagedFile& file) {
    const int in = ::open(file.temp.c_str(), O_RDONLY | O_CLOEXEC);
    const int out = in < 0 ? -1 : ::open(file.target.c_str(), O_WRONLY | O_CLOEXEC);
    int err = errno;
    bool ok = in >= 0 && out >= 0;
    char buf[1 << 16];
    while (ok) {
        const ssize_t n = ::read(in, buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            ok = n == 0;
            err = errno;
            break;
        }
        ok = write_all(out, buf, static_cast<std::size_t>(n));
        err = errno;
    }
    if (in >= 0) ::close(in);
    if (out >= 0) ::close(out);
    ::unlink(file.temp.c_str());
    if (!ok) fail(kExitIo, file.target + ": cannot write: " + std::strerror(err));
}

// Renames the staged file into place (or copies it into a device). On failure the temporary
// is removed.
inline void commit_staged(const StagedFile& file) {
    if (file.through) {
        write_through(file);
        return;
    }
    if (std::rename(file.temp.c_str(), file.target.c_str()) != 0) {
        const int err = errno;
        ::unlink(file.temp.c_str());
        fail(kExitCantCreate, file.target + ": cannot rename into place: " + std::strerror(err));
    }
    if (file.folder.empty()) return;
    const int dfd = ::open(file.folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        ::fsync(dfd);  // best effort: make the rename durable
        ::close(dfd);
    }
}

inline void discard_staged(const StagedFile& file) noexcept { ::unlink(file.temp.c_str()); }

// Commits several staged files as one: all of them end up in place, or none, and then the files
// that were at their targets before are back as they were (an input edited in place included).
// Targets that cannot take a file (a folder) or that name one file twice are refused before
// anything moves. A file already at a target is kept under a hard link beside it until every
// rename has succeeded; where no link can be made (a filesystem without them, Linux's protected
// hard links) that target is committed last, so that a failure before it still rolls back. A
// single file is just renamed. On failure every temporary is removed.
inline void commit_together(const std::vector<StagedFile>& staged) {
    namespace fs = std::filesystem;
    for (const StagedFile& f : staged) {
        std::error_code ec;
        if (!f.through && fs::is_directory(f.target, ec)) {
            for (const StagedFile& g : staged) discard_staged(g);
            fail(kExitCantCreate, f.target + ": is a folder");
        }
    }
    if (staged.size() == 1) {
        commit_staged(staged[0]);
        return;
    }
    std::vector<std::string> backups(staged.size());
    std::vector<std::size_t> order, unprotected;  // commit order: protected targets first
    auto drop_backups = [&] {
        for (const std::string& b : backups)
            if (!b.empty()) ::unlink(b.c_str());
    };
    try {
        for (std::size_t i = 0; i < staged.size(); ++i) {
            const StagedFile& f = staged[i];
            std::error_code ec;
            for (std::size_t j = 0; j < i; ++j)
                if (clearly_same_file(f.target, staged[j].target))
                    fail(kExitUsage, f.target + ": two outputs of one job name this file");
            if (f.through || !fs::exists(fs::symlink_status(f.target, ec))) {
                order.push_back(i);
                continue;
            }
            const fs::path target(f.target);
            const fs::path backup = target.parent_path() /
                                    temp_file_name(target.filename().string(), ".old" + unique_temp_suffix());
            if (::link(f.target.c_str(), backup.c_str()) == 0) {
                backups[i] = backup.string();
                order.push_back(i);
            } else {
                unprotected.push_back(i);
            }
        }
    } catch (...) {
        drop_backups();
        for (const StagedFile& f : staged) discard_staged(f);
        throw;
    }
    order.insert(order.end(), unprotected.begin(), unprotected.end());
    std::size_t placed = 0;
    try {
        for (; placed < order.size(); ++placed) commit_staged(staged[order[placed]]);
    } catch (...) {
        for (std::size_t p = 0; p < placed; ++p) {
            const std::size_t i = order[p];
            if (staged[i].through) continue;  // a device written through cannot be taken back
            if (backups[i].empty()) {
                ::unlink(staged[i].target.c_str());  // there was no file before (or it could not be kept)
            } else {
                // Put back; if that fails, the old file stays under its backup name (not dropped).
                std::rename(backups[i].c_str(), staged[i].target.c_str());
                backups[i].clear();
            }
        }
        for (std::size_t p = placed + 1; p < order.size(); ++p) discard_staged(staged[order[p]]);
        drop_backups();
        throw;
    }
    drop_backups();
}

}  // namespace spt
