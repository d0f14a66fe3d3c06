// The contract every splinetree tool follows: --help, --version, -q, -j/--threads; errors as
// one line "splinetree-NAME: message" on stderr with a sysexits-style exit code.
#pragma once

#include <functional>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "spt/cli_checks.hpp"
#include "spt/errors.hpp"
#include "spt/staged_file.hpp"

namespace spt {

struct CommonOptions {
    bool quiet = false;
    int threads = 0;  // 0 = all cores
};

// For a tool whose input and output are files of different kinds (an image and a container): an
// output naming the input would replace it by the other kind, a mistake refused before any work.
inline void refuse_output_over_input(const std::string& input, const std::string& output) {
    if (input != "-" && output != "-" && clearly_same_file(input, output))
        fail(kExitUsage, output + ": -o names the input file (it would be replaced)");
}

// A node-list option given with nothing in it ("--nodes ''"): refused, not read as "no list".
// `shown`: the container's name for the message.
inline void refuse_empty_node_list(const CLI::Option& option, const std::string& shown) {
    if (option.count() > 0 && option.as<std::string>().empty())
        fail(kExitUsage, shown + ": " + option.get_name() + ": an empty node list");
}

// "splinetree-TOOL VERSION (container format ...)", what --version prints.
std::string version_text(const std::string& tool);

// The exit code and one-line message for the exception being handled (call inside a catch
// block): run_tool's rule for a whole run, and a batch's for each of its jobs.
struct Failure {
    int exit_code;
    std::string message;
};
Failure current_failure();

// A JSON value as one line of output; bytes that are not UTF-8 (in a file name) are replaced,
// not thrown on.
inline std::string json_line(const nlohmann::json& value, int indent = -1) {
    return value.dump(indent, ' ', false, nlohmann::json::error_handler_t::replace);
}

// Runs a tool: `setup` declares its options on the app, `run` does the work after parsing.
// (Compiled once in cli.cpp: CLI11's parser and help formatter are most of a tool's compile.)
int run_tool(int argc, char** argv, const std::string& tool, const std::string& description,
             const std::function<void(CLI::App&, CommonOptions&)>& setup,
             const std::function<void(const CommonOptions&)>& run);

}  // namespace spt
