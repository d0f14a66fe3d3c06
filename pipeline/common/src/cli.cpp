// The tool contract of cli.hpp, compiled once.
#include "spt/cli.hpp"
#include "spt/container.hpp"  // (the format version only)

#include <malloc.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <iostream>
#include <new>
#include <stdexcept>

#ifndef SPLINETREE_VERSION
#define SPLINETREE_VERSION "0.0.0"
#endif

namespace spt {
namespace {

// Freed blocks up to 64 MiB stay in the heap for the next allocation instead of going back to
// the kernel: a stage allocates and frees arrays of the image's or the container's size many
// times (masks per edit operation, decode and rebuild buffers), and every fresh page costs a
// fault on first touch (~5 us in a VM). Larger blocks are mapped and returned as before.
void keep_freed_memory() {
    ::mallopt(M_MMAP_THRESHOLD, 64 << 20);
    ::mallopt(M_TRIM_THRESHOLD, 64 << 20);
}

// CLI11 2.1 reads integers with strtoll(base 0): "010" would be octal 8, "0x8" hex 8, "09" an
// error, and a number past 64 bits would be clamped. Every integer option takes decimal digits
// only (leading zeros dropped, an optional sign) and refuses one too large for 64 bits; the
// option's own type and range checks follow.
void read_integers_as_decimal(CLI::App& app) {
    for (CLI::Option* option : app.get_options()) {
        const std::string type = option->get_type_name();
        const bool is_unsigned = type.starts_with("UINT");
        if (!is_unsigned && !type.starts_with("INT")) continue;
        option->transform(CLI::Validator(
            [is_unsigned](std::string& value) -> std::string {
                const std::size_t sign = !value.empty() && (value[0] == '-' || value[0] == '+') ? 1 : 0;
                if (sign == value.size() || value.find_first_not_of("0123456789", sign) != std::string::npos)
                    return "expected a decimal integer, got '" + value + "'";
                const std::size_t first = value.find_first_not_of('0', sign);
                const std::string digits = first == std::string::npos ? "0" : value.substr(first);
                const std::string limit = is_unsigned ? "18446744073709551615"
                                          : value[0] == '-' ? "9223372036854775808" : "9223372036854775807";
                if (digits.size() > limit.size() || (digits.size() == limit.size() && digits > limit))
                    return "value " + value + " is out of range";
                value = value.substr(0, sign) + digits;
                return {};
            },
            "", "decimal"));
    }
}

}  // namespace

std::string version_text(const std::string& tool) {
    const std::string format = std::to_string(kFormatMajor) + "." + std::to_string(kFormatMinor);
    return "splinetree-" + tool + " " SPLINETREE_VERSION " (container format " + format + ": reads " +
           std::to_string(kFormatMajor) + ".x, writes " + format + ")";
}

Failure current_failure() {
    try {
        throw;
    } catch (const Error& e) {
        return {e.exit_code, e.what()};
    } catch (const std::bad_alloc&) {
        try {
            return {kExitIo, noted_input().empty() ? "out of memory" : noted_input() + ": out of memory"};
        } catch (const std::bad_alloc&) {
            return {kExitIo, "out of memory"};  // fits a string's own buffer: allocates nothing
        }
    } catch (const std::exception& e) {
        return {kExitData, e.what()};
    }
}

int run_tool(int argc, char** argv, const std::string& tool, const std::string& description,
             const std::function<void(CLI::App&, CommonOptions&)>& setup,
             const std::function<void(const CommonOptions&)>& run) {
    CLI::App app{description, "splinetree-" + tool};
    CommonOptions common;
    app.set_version_flag("--version", version_text(tool));
    app.add_flag("-q,--quiet", common.quiet, "Print nothing but errors");
    app.add_option("-j,--threads", common.threads, "Worker threads (0 = all cores)")->check(CLI::Range(0, 1024));
    // Hidden: parse and check the arguments, then stop (make checks a manifest's options so).
    bool check_only = false;
    app.add_flag("--check-options", check_only)->group("");
    setup(app, common);
    read_integers_as_decimal(app);
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::cerr << "splinetree-" << tool << ": " << e.what() << " (see --help)\n";
        return kExitUsage;
    }
    // An empty output path ('-o ""', often an unset shell variable) names no file.
    for (const char* name : {"--output", "--render", "--report"})
        if (const CLI::Option* o = app.get_option_no_throw(name); o != nullptr && o->count() > 0 && o->as<std::string>().empty()) {
            std::cerr << "splinetree-" << tool << ": " << name << ": an empty path\n";
            return kExitUsage;
        }
    if (check_only) return kExitOk;
    keep_freed_memory();
    // Past a file-size limit (ulimit -f) a write then fails with EFBIG, which the writers report
    // (exit 74, the temporary file removed), instead of SIGXFSZ ending the process mid-write.
    std::signal(SIGXFSZ, SIG_IGN);
    try {
        run(common);
        // What went to stdout (a report, JSON lines) must have arrived, or the run failed.
        errno = 0;
        if (!std::cout.flush())
            fail(kExitIo, std::string("<stdout>: write error") + (errno != 0 ? std::string(": ") + std::strerror(errno) : ""));
    } catch (const std::exception&) {
        const Failure f = current_failure();
        std::cerr << "splinetree-" << tool << ": " << f.message << "\n";
        return f.exit_code;
    }
    return kExitOk;
}

}  // namespace spt
