// One error type for every stage: a one-line message and the sysexits-style exit code the
// tools return (64 usage, 65 invalid data, 66 missing input, 73 cannot create, 74 I/O).
#pragma once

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
// opened on this thread (the readers note it; a batch job reads and runs on one thread, and a
// single command's workers throw to the thread that read its input). A tool that runs out of
// memory says "FILE: out of memory".
inline std::string& noted_input_slot() {
    thread_local std::string shown;
    return shown;
}
inline void note_input(const std::string& path) { noted_input_slot() = shown_path(path); }
inline const std::string& noted_input() { return noted_input_slot(); }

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
