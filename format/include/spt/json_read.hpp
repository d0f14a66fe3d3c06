// Reading JSON that comes from outside (container chunks, scripts, manifests): nesting is
// bounded, because nlohmann::json destroys and prints values recursively: a 200 kB document
// nested 100,000 deep overflows the stack of whatever holds it.
#pragma once

#include <nlohmann/json.hpp>

#include <stdexcept>
#include <string>

namespace spt {

inline constexpr int kMaxJsonDepth = 256;

struct JsonTooDeep : std::runtime_error {
    JsonTooDeep() : std::runtime_error("nested deeper than " + std::to_string(kMaxJsonDepth) + " levels") {}
};

inline bool within_json_depth(int depth, nlohmann::json::parse_event_t, nlohmann::json&) {
    if (depth > kMaxJsonDepth) throw JsonTooDeep();
    return true;
}

// Throws nlohmann::json::exception (syntax; out_of_range for numbers such as 1e400) or JsonTooDeep.
template <class Input>
nlohmann::json parse_json(Input&& input) {
    return nlohmann::json::parse(std::forward<Input>(input), within_json_depth);
}
template <class Iterator>
nlohmann::json parse_json(Iterator first, Iterator last) {
    return nlohmann::json::parse(first, last, within_json_depth);
}

// The message of a parse failure without the library's "[json.exception.parse_error.101] " prefix.
inline std::string json_error_text(const std::exception& e) {
    std::string what = e.what();
    if (what.starts_with("[json.exception.")) {
        const auto end = what.find("] ");
        if (end != std::string::npos) what = what.substr(end + 2);
    }
    return what;
}

}  // namespace spt
