#pragma once

// What the parts of `fdi bench` share: the missing number, numbers and text as the CSV files and
// gnuplot scripts of the report write them, and the text of a config as it decides results.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "fdi/config.hpp"

namespace fdi::bench_text {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Every digit of a double; "" for NaN.
inline std::string Full(double value) {
  if (std::isnan(value)) return "";
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

// A CSV field, quoted when it holds a comma, a quote or a line break.
inline std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + "\"";
}

// A string literal of gnuplot.
inline std::string GnuplotString(const std::string& text) {
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') quoted += '\\';
    quoted += c;
  }
  return quoted + "\"";
}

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
