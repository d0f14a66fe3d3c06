// One error type for every stage: a one-line message and the sysexits-style exit code the
// tools return (64 usage, 65 invalid data, 66 missing input, 73 cannot create, 74 I/O).
#pragma once

#include <mutex>
#include <new>
#include <stdexcept>
#include <string>

namespace spt {

enum ExitCode : int {
    kExitOk = 0,
    kExitUsage = 64,
    kExitData = 65,
    kExitNoInput = 66,
    kExitCantCreate = 73,
    kExitIo = 74,
};

struct Error : std::runtime_error {
    int exit_code;
    Error(int code, const std::string& message) : std::runtime_error(message), exit_code(code) {}
};

[[noreturn]] inline void fail(int code, const std::string& message) { throw Error(code, message); }

// How messages name a path: '-' (stdin) is "<stdin>", as the container reader says it.
inline std::string shown_path(const std::string& path) { return path == "-" ? "<stdin>" : path; }

// The input a failure that names no file is said of: the last container or image a reader
// opened (the readers note it). A tool that runs out of memory says "FILE: out of memory".
inline std::string& noted_input_slot() {
    static std::string shown;
    return shown;
}
inline std::mutex& noted_input_mutex() {
    static std::mutex m;
    return m;
}
inline void note_input(const std::string& path) {
    const std::lock_guard lock(noted_input_mutex());
    noted_input_slot() = shown_path(path);
}
inline std::string noted_input() {
    const std::lock_guard lock(noted_input_mutex());
    return noted_input_slot();
}

// Runs `step`; an spt::Error it throws gets `file: ` in front unless its message names the file
// already (stage errors say what is wrong with the data, the caller knows which file held it).
// Running out of memory is said of the file too (exit 74): its data asked for more than there is.
template <class Step>
decltype(auto) naming_file(const std::string& file, Step&& step) {
    try {
        return step();
    } catch (const Error& e) {
        const std::string what = e.what(), shown = shown_path(file);
        if (what.starts_with(shown + ":")) throw;
        fail(e.exit_code, shown + ": " + what);
    } catch (const std::bad_alloc&) {
        fail(kExitIo, shown_path(file) + ": out of memory");
    }
}

}  // namespace spt
