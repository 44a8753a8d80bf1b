#pragma once

// The linear plugin's model file (JSON, format "fdi.linear" version 1):
//
//   {"format": "fdi.linear", "version": 1, "inputs": ["u1", "u1[-1]"], "targets": ["y_m"],
//    "weights": [[...], ...], "bias": [...], "training": {...}}
//
// one weight row and one bias per target, one weight per input in each row.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace fdi::linear {

inline constexpr const char* kModelFormat = "fdi.linear";
inline constexpr int kModelFormatVersion = 1;
// A model file holds a weight per input and target: a few numbers, read whole.
inline constexpr std::uint64_t kMaxModelFileBytes = std::uint64_t{512} << 20;

struct ModelFile {
  Eigen::MatrixXd weights;  // targets x inputs
  Eigen::VectorXd bias;     // one per target
};

/// Parses and checks a model file's text for a model with these `inputs` (as text, delays
/// included: "U_m[-25]") and `targets`: JSON syntax, format name and version, the inputs and
/// targets it was trained for, no other key and no key twice, numbers only, the weight shapes,
/// finite values. Each failure is an
/// fdi::DataError that begins with `where` (the file and the section).
ModelFile FromJson(const std::string& text, const std::string& where,
                   const std::vector<std::string>& inputs, const std::vector<std::string>& targets);

}  // namespace fdi::linear
