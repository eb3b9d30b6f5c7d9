// Validators for flags whose type alone does not say what is accepted.
#pragma once

#include <CLI/CLI.hpp>
#include <charconv>
#include <cstdint>
#include <string>

namespace galvaplan::cli {

/// A seed: decimal digits only, within [0, 2^64 − 1] (CLI11 would wrap "-1" and saturate a
/// number too large for 64 bits).
inline CLI::Validator SeedValidator() {
  return CLI::Validator(
      [](std::string& s) -> std::string {
        std::uint64_t v = 0;
        const char* end = s.data() + s.size();
        const auto [ptr, ec] = std::from_chars(s.data(), end, v);
        const bool digits = !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
        if (!digits || ec != std::errc() || ptr != end) {
          return "must be an integer in [0, 18446744073709551615], got '" + s.substr(0, 40) + "'";
        }
        return {};
      },
      "UINT64");
}

}  // namespace galvaplan::cli
