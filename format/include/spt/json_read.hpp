// Reading JSON that comes from outside (container chunks, scripts, manifests): nesting is
// bounded, because nlohmann::json destroys and prints values recursively: a 200 kB document
// nested 100,000 deep overflows the stack of whatever holds it.
#pragma once

#include <nlohmann/json.hpp>

#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace spt {

inline constexpr int kMaxJsonDepth = 256;

struct JsonTooDeep : std::runtime_error {
    JsonTooDeep() : std::runtime_error("nested deeper than " + std::to_string(kMaxJsonDepth) + " levels") {}
};

// A key given twice in one object: nlohmann::json keeps the last one, so {"op": "remove", "op":
// "keep"} would run `keep` without a word.
struct JsonDuplicateKey : std::runtime_error {
    explicit JsonDuplicateKey(const std::string& key) : std::runtime_error("duplicate key \"" + key + "\"") {}
};

// The parser callback: bounds the nesting and refuses duplicate keys (the keys of each open object).
class JsonReadChecks {
public:
    bool operator()(int depth, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
        using Event = nlohmann::json::parse_event_t;
        if (depth > kMaxJsonDepth) throw JsonTooDeep();
        if (event == Event::object_start) {
            open_->emplace_back();
        } else if (event == Event::object_end) {
            if (!open_->empty()) open_->pop_back();
        } else if (event == Event::key && !open_->empty()) {
            const std::string& key = parsed.get_ref<const std::string&>();
            if (!open_->back().insert(key).second) throw JsonDuplicateKey(key);
        }
        return true;
    }

private:
    // Shared by the copies std::function makes of the callback.
    std::shared_ptr<std::vector<std::set<std::string>>> open_ = std::make_shared<std::vector<std::set<std::string>>>();
};

// Throws nlohmann::json::exception (syntax; out_of_range for numbers such as 1e400), JsonTooDeep
// or JsonDuplicateKey.
template <class Input>
nlohmann::json parse_json(Input&& input) {
    return nlohmann::json::parse(std::forward<Input>(input), JsonReadChecks());
}
template <class Iterator>
nlohmann::json parse_json(Iterator first, Iterator last) {
    return nlohmann::json::parse(first, last, JsonReadChecks());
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
