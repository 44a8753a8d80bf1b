#pragma once

// What the parts of `fdi bench` share: the missing number, and the text of a config as it
// decides results.

#include <algorithm>
#include <limits>
#include <string>
#include <vector>

#include "fdi/config.hpp"

namespace fdi::bench_text {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The text of a config as it decides results: sections, keys, values and the folders relative
// paths are taken from; with `only_prefixes`, only the sections named so or below.
inline std::string ConfigText(const Config& config, const std::vector<std::string>* only_prefixes) {
  std::string text;
  for (const auto& section : config.sections()) {
    if (only_prefixes != nullptr &&
        std::none_of(only_prefixes->begin(), only_prefixes->end(), [&](const std::string& p) {
          return section.name == p || section.name.starts_with(p + ".");
        })) {
      continue;
    }
    text += "[" + section.name + "]\n";
    for (const auto& e : section.entries) {
      text += e.key + " = " + e.value + "    @" + e.base_dir.string() + "\n";
    }
  }
  return text;
}

}  // namespace fdi::bench_text
