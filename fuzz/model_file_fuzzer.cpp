// Feeds a model file to both JSON model loaders: the mlp plugin's fdi::mlp::FromJson and the
// linear plugin's fdi::linear::FromJson. What the mlp loader accepts is run as the plugin runs
// it (Network::Predict on a scaled input), shown to thresholds as a NetworkView (checked,
// evaluated, folded) and written back with ToJson, which must read back to the same network.
// The linear loader checks the file against a config's inputs and targets: those the file
// names when it names them as lists of text, else one input `u` and one target `y`.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "fdi/error.hpp"
#include "fdi/network_view.hpp"
#include "fuzz/fuzz_support.hpp"
#include "plugins/linear/model_file.hpp"
#include "plugins/mlp/model_file.hpp"

namespace {

using fdi::fuzz::Require;

fdi::NetworkView ViewOf(const fdi::mlp::ModelFile& f) {
  fdi::NetworkView view;
  for (const auto& in : f.inputs) view.inputs.push_back(in.ToString());
  view.outputs = f.outputs;
  view.input_offset = f.input_offset;
  view.input_scale = f.input_scale;
  view.layers = f.network.layers();
  view.output_offset = f.output_offset;
  view.output_scale = f.output_scale;
  return view;
}

void RunMlp(const std::string& text) {
  fdi::mlp::ModelFile f;
  try {
    f = fdi::mlp::FromJson(text, "fuzz.json");
  } catch (const fdi::Error&) {
    return;
  }
  const Eigen::Index n_in = f.network.input_size();
  Require(n_in == static_cast<Eigen::Index>(f.inputs.size()), "the network takes every input");
  Require(f.network.output_size() == static_cast<int>(f.targets.size()),
          "the network gives every target");
  // The plugin's prediction of one sample: x = offset + 1, scaled, through the network.
  const Eigen::VectorXd x = f.input_offset.array() + 1.0;
  const Eigen::VectorXd z = (x - f.input_offset).cwiseProduct(f.input_scale);
  Eigen::VectorXd y(f.network.output_size());
  f.network.Predict(z.data(), y.data());

  const fdi::NetworkView view = ViewOf(f);
  try {
    view.Check();
    (void)view.Evaluate(x);
    (void)view.Folded().Evaluate(x);
  } catch (const fdi::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    Require(false, "the network view of an accepted model file passes its check");
  }

  fdi::mlp::ModelFile back;
  try {
    back = fdi::mlp::FromJson(fdi::mlp::ToJson(f).dump(), "fuzz.json written back");
  } catch (const fdi::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    Require(false, "an accepted model file written back reads back");
  }
  Require(back.network.layers().size() == f.network.layers().size(),
          "a model file written back has its layers");
  for (std::size_t l = 0; l < f.network.layers().size(); ++l) {
    const auto& a = f.network.layers()[l];
    const auto& b = back.network.layers()[l];
    Require(a.weights == b.weights && a.bias == b.bias && a.activation == b.activation,
            "a model file written back has its weights");
  }
  Require(back.input_offset == f.input_offset && back.input_scale == f.input_scale &&
              back.output_offset == f.output_offset && back.output_scale == f.output_scale,
          "a model file written back has its scaling");
}

// A list of text the file holds at `key`, or `fallback`.
std::vector<std::string> Names(const nlohmann::json& j, const char* key,
                               std::vector<std::string> fallback) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_array()) return fallback;
  std::vector<std::string> names;
  for (const auto& item : j[key]) {
    if (!item.is_string()) return fallback;
    names.push_back(item.get<std::string>());
  }
  return names;
}

void RunLinear(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  const auto inputs = Names(j, "inputs", {"u"});
  const auto targets = Names(j, "targets", {"y"});
  fdi::linear::ModelFile m;
  try {
    m = fdi::linear::FromJson(text, "fuzz.json", inputs, targets);
  } catch (const fdi::Error&) {
    return;
  }
  Require(m.weights.rows() == static_cast<Eigen::Index>(targets.size()) &&
              m.weights.cols() == static_cast<Eigen::Index>(inputs.size()) &&
              m.bias.size() == m.weights.rows(),
          "a linear model has a weight row and a bias per target, a weight per input");
  // As the plugin predicts, and as thresholds see it.
  const Eigen::VectorXd x = Eigen::VectorXd::Ones(m.weights.cols());
  const Eigen::VectorXd y = m.weights * x + m.bias;
  (void)y;
  fdi::NetworkView view;
  view.inputs = inputs;
  view.outputs = targets;
  view.input_offset = Eigen::VectorXd::Zero(m.weights.cols());
  view.input_scale = Eigen::VectorXd::Ones(m.weights.cols());
  view.output_offset = Eigen::VectorXd::Zero(m.weights.rows());
  view.output_scale = Eigen::VectorXd::Ones(m.weights.rows());
  view.layers = {fdi::DenseLayer{m.weights, m.bias, fdi::Activation::kIdentity}};
  try {
    view.Check();
    (void)view.Evaluate(x);
  } catch (const fdi::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    Require(false, "the network view of an accepted linear model passes its check");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  RunMlp(text);
  RunLinear(text);
  return 0;
}
