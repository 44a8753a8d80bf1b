#include "model_file.hpp"

#include <string_view>

#include <nlohmann/json.hpp>

#include "fdi/error.hpp"
#include "fdi/json.hpp"
#include "fdi/text.hpp"

namespace fdi::linear {

ModelFile FromJson(const std::string& text, const std::string& where,
                   const std::vector<std::string>& inputs,
                   const std::vector<std::string>& targets) {
  const auto n_in = static_cast<Eigen::Index>(inputs.size());
  const auto n_out = static_cast<Eigen::Index>(targets.size());
  const nlohmann::json j = ParseJson(text, where);
  ModelFile m;
  try {
    if (j.at("format") != kModelFormat) {
      throw DataError(where + " has format '" + JsonShown(j.at("format")) + "', expected '" +
                      kModelFormat + "'.");
    }
    if (j.at("version") != kModelFormatVersion) {
      throw DataError(where + " has format version " + JsonShown(j.at("version")) +
                      ", this plugin reads version " + std::to_string(kModelFormatVersion) + ".");
    }
    for (const auto& item : j.items()) {
      const std::string& key = item.key();
      if (key != "format" && key != "version" && key != "inputs" && key != "targets" &&
          key != "weights" && key != "bias" && key != "training") {
        throw DataError(where + " has no key " + Quote(key) +
                        "; its keys are format, version, inputs, targets, weights, bias, "
                        "training.");
      }
    }
    if (j.at("inputs").get<std::vector<std::string>>() != inputs ||
        j.at("targets").get<std::vector<std::string>>() != targets) {
      throw DataError(where + " was trained for inputs " + JsonShown(j.at("inputs")) +
                      " and targets " + JsonShown(j.at("targets")) +
                      ", which differ from the config's; retrain with `fdi train`.");
    }
    // Each number a number: get<double>() would read true as 1.
    const auto numbers = [&](const nlohmann::json& v, const std::string& key) {
      std::vector<double> out;
      for (std::size_t i = 0; i < JsonArray(v, key).size(); ++i) {
        out.push_back(JsonNumber(v[i], key + "[" + std::to_string(i) + "]"));
      }
      return out;
    };
    std::vector<std::vector<double>> rows;
    const nlohmann::json& weight_rows = JsonArray(j.at("weights"), "weights");
    for (std::size_t r = 0; r < weight_rows.size(); ++r) {
      rows.push_back(numbers(weight_rows[r], "weights[" + std::to_string(r) + "]"));
    }
    const auto bias = numbers(j.at("bias"), "bias");
    if (rows.size() != static_cast<std::size_t>(n_out) ||
        bias.size() != static_cast<std::size_t>(n_out)) {
      throw DataError(where + " has " + std::to_string(rows.size()) + " weight rows and " +
                      std::to_string(bias.size()) + " biases; expected " + std::to_string(n_out) +
                      " of each.");
    }
    m.weights.resize(n_out, n_in);
    for (std::size_t r = 0; r < rows.size(); ++r) {
      if (rows[r].size() != static_cast<std::size_t>(n_in)) {
        throw DataError(where + ": weight row " + std::to_string(r + 1) + " has " +
                        std::to_string(rows[r].size()) + " values; expected " +
                        std::to_string(n_in) + ".");
      }
      for (std::size_t c = 0; c < rows[r].size(); ++c) {
        m.weights(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[r][c];
      }
    }
    m.bias = Eigen::Map<const Eigen::VectorXd>(bias.data(), n_out);
    if (!m.weights.allFinite() || !m.bias.allFinite()) {
      throw DataError(where + " holds a non-finite weight.");
    }
  } catch (const nlohmann::json::exception& e) {
    throw DataError(where + " is malformed: " + e.what());
  } catch (const DataError& e) {
    if (std::string_view(e.what()).starts_with(where)) throw;
    throw DataError(where + " is malformed: " + e.what() + ".");
  }
  return m;
}

}  // namespace fdi::linear
