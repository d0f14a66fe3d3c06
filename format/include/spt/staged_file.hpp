// A file written completely under a temporary name beside its target, not yet in place. The
// atomic writers are "stage, then commit"; a job that writes several files (edit --batch)
// stages them all and commits only when every one was written, so a failing job leaves none.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "spt/errors.hpp"

namespace spt {

struct StagedFile {
    std::string temp;    // the complete file, in the target's folder (so the rename is atomic)
    std::string target;
    std::string folder;  // non-empty: fsync it after the rename (durable writes)
};

// Renames the staged file into place. On failure the temporary is removed.
inline void commit_staged(const StagedFile& file) {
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

}  // namespace spt
