#pragma once

// The mlp plugin's model file (JSON, format "fdi.mlp" version 1) and the NNSYSID import.
//
//   {"format": "fdi.mlp", "version": 1,
//    "inputs": ["theta_m", "Y_m", "U_m[-25]"], "delays": [0, 0, 25],
//    "targets": ["U_m"], "outputs": ["U_m_hat"],
//    "input_offset": [...], "input_scale": [...],  (z0 = (x - offset) .* scale)
//    "layers": [{"activation": "tanh", "weights": [[...], ...], "bias": [...]}, ...],
//    "output_offset": [...], "output_scale": [...], (y = z_L .* scale + offset)
//    "training": {...}}

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "fdi/channel.hpp"
#include "network.hpp"

namespace fdi::mlp {

inline constexpr const char* kModelFormat = "fdi.mlp";
inline constexpr int kModelFormatVersion = 1;

/// Limits of a network, from `hidden` or from a file: the neurons of a layer, and the parameters
/// (weights and biases) of the whole network. A model file holds at most kMaxModelFileBytes,
/// enough for kMaxParameters written as JSON.
inline constexpr int kMaxNeurons = 100000;
inline constexpr double kMaxParameters = 10e6;
inline constexpr std::uint64_t kMaxModelFileBytes = std::uint64_t{512} << 20;

/// The weights and biases of a network of `inputs` inputs, layers of `layers` neurons (the
/// hidden ones, then the outputs); a double, so that no count overflows.
double ParameterCount(double inputs, const std::vector<double>& layers);

struct ModelFile {
  std::vector<ChannelRef> inputs;
  std::vector<std::string> targets, outputs;
  Network network;
  Eigen::VectorXd input_offset, input_scale, output_offset, output_scale;
  nlohmann::json training = nlohmann::json::object();
};

nlohmann::json ToJson(const ModelFile& file);

/// Parses and checks a model file's text: JSON syntax (no key twice), format name and version, no
/// unknown key, every key's type, shapes that chain, the network limits, finite values. Each
/// failure is an fdi::DataError that begins with `where` (the file and the section) and names
/// the key.
ModelFile FromJson(const std::string& text, const std::string& where);

/// A network trained with the NNSYSID toolbox (Norgaard): W1 is hidden x (inputs + 1) and W2
/// outputs x (hidden + 1), each with the bias in its last column, tanh hidden and linear output
/// units; text matrices, one row per line, numbers separated by blanks or commas, `%` and `#`
/// comments. The optional scale files hold one row per input (output): mean, standard
/// deviation, as NNSYSID's dscale gives them; without them the network works on raw values.
ModelFile ReadNnsysid(const std::filesystem::path& w1, const std::filesystem::path& w2,
                      const std::filesystem::path& input_scale,
                      const std::filesystem::path& output_scale, int inputs, int outputs);

}  // namespace fdi::mlp
