// Option value checks shared by the tools and the stage option headers.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>

#include <CLI/CLI.hpp>

namespace spt {

// Number checks for options. CLI11's NonNegativeNumber and PositiveNumber print their upper bound,
// the largest double, as a 300-digit number, and its Range lets NaN through; these say plainly
// what is wanted, and every number must be finite (nan, inf and 1e999 are refused).
inline bool finite_number(const std::string& text, double& v) {
    char* end = nullptr;
    v = std::strtod(text.c_str(), &end);
    return end != text.c_str() && *end == '\0' && std::isfinite(v);
}
// A finite number that `fits` accepts; else "must be <wanted> (got TEXT)".
template <class Fits>
CLI::Validator finite_number_check(Fits fits, const std::string& wanted, const char* name) {
    return CLI::Validator(
        [=](std::string& text) -> std::string {
            double v = 0;
            return finite_number(text, v) && fits(v) ? std::string() : "must be " + wanted + " (got " + text + ")";
        },
        name);
}
inline const CLI::Validator kNonNegative =
    finite_number_check([](double v) { return v >= 0; }, "a finite number >= 0", "NONNEGATIVE");
inline const CLI::Validator kPositive =
    finite_number_check([](double v) { return v > 0; }, "a finite number > 0", "POSITIVE");
inline const CLI::Validator kFinite = finite_number_check([](double) { return true; }, "a finite number", "FINITE");
inline const CLI::Validator kFraction =
    finite_number_check([](double v) { return v >= 0 && v <= 1; }, "a number from 0 to 1", "[0, 1]");

// Decimal digits that fit 64 unsigned bits (CLI11 would clamp 2^64 and wrap -1 to 2^64 - 1).
inline const CLI::Validator kUnsigned64(
    [](std::string& text) -> std::string {
        const bool digits = !text.empty() && text.size() <= 20 &&
                            text.find_first_not_of("0123456789") == std::string::npos;
        errno = 0;
        if (digits) std::strtoull(text.c_str(), nullptr, 10);
        return digits && errno == 0 ? std::string() : "must be a whole number from 0 to 18446744073709551615 (got " + text + ")";
    },
    "UINT64");

}  // namespace spt
