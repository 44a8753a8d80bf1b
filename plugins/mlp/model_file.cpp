#include "model_file.hpp"

#include <algorithm>
#include <cmath>
#include <initializer_list>

#include "fdi/error.hpp"
#include "fdi/io.hpp"
#include "fdi/json.hpp"
#include "fdi/params.hpp"
#include "fdi/text.hpp"

namespace fdi::mlp {

double ParameterCount(double inputs, const std::vector<double>& layers) {
  double count = 0.0;
  for (const double neurons : layers) {
    count += (inputs + 1.0) * neurons;
    inputs = neurons;
  }
  return count;
}

namespace {

using nlohmann::json;

// Refuses a key of `object` that is not in `known`, naming the known ones.
void OnlyKnownKeys(const json& object, std::initializer_list<const char*> known,
                   const std::string& where, const std::string& what) {
  for (const auto& item : object.items()) {
    if (std::find_if(known.begin(), known.end(), [&](const char* k) { return item.key() == k; }) ==
        known.end()) {
      std::string names;
      for (const char* k : known) names += std::string(names.empty() ? "" : ", ") + k;
      throw DataError(where + ": " + what + " has no key " + Quote(item.key()) + "; its keys are " +
                      names + ".");
    }
  }
}

std::vector<double> ToVector(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

const json& Key(const json& j, const std::string& key, const std::string& where) {
  const auto it = j.find(key);
  if (it == j.end()) throw DataError(where + " has no '" + key + "'.");
  return *it;
}

[[noreturn]] void Bad(const std::string& where, const std::string& key, const std::string& what) {
  throw DataError(where + ": '" + key + "' " + what + ".");
}

double Number(const json& v, const std::string& where, const std::string& key) {
  if (!v.is_number()) Bad(where, key, "holds " + JsonShown(v) + ", not a number");
  const double x = v.get<double>();
  if (!std::isfinite(x)) Bad(where, key, "holds a value that is not finite");
  return x;
}

Eigen::VectorXd Numbers(const json& v, const std::string& where, const std::string& key) {
  if (!v.is_array()) Bad(where, key, "must be a list of numbers");
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) {
    out[static_cast<Eigen::Index>(i)] = Number(v[i], where, key + "[" + std::to_string(i) + "]");
  }
  return out;
}

std::vector<std::string> Strings(const json& v, const std::string& where, const std::string& key) {
  if (!v.is_array()) Bad(where, key, "must be a list of names");
  std::vector<std::string> out;
  for (const auto& item : v) {
    if (!item.is_string()) Bad(where, key, "holds " + JsonShown(item) + ", not a name");
    out.push_back(item.get<std::string>());
  }
  return out;
}

Activation ActivationOf(const json& v, const std::string& where, const std::string& key) {
  for (const Activation a :
       {Activation::kIdentity, Activation::kTanh, Activation::kLogistic, Activation::kRelu}) {
    if (v.is_string() && v.get<std::string>() == ActivationName(a)) return a;
  }
  Bad(where, key, "is " + JsonShown(v) + "; known: identity, tanh, logistic, relu");
}

void CheckSize(const Eigen::VectorXd& v, Eigen::Index size, const std::string& where,
               const std::string& key, const std::string& of) {
  if (v.size() != size) {
    Bad(where, key,
        "has " + std::to_string(v.size()) + " values for " + std::to_string(size) + " " + of);
  }
}

}  // namespace

nlohmann::json ToJson(const ModelFile& f) {
  json j;
  j["format"] = kModelFormat;
  j["version"] = kModelFormatVersion;
  j["inputs"] = json::array();
  j["delays"] = json::array();
  for (const auto& in : f.inputs) {
    j["inputs"].push_back(in.ToString());
    j["delays"].push_back(in.delay);
  }
  j["targets"] = f.targets;
  j["outputs"] = f.outputs;
  j["input_offset"] = ToVector(f.input_offset);
  j["input_scale"] = ToVector(f.input_scale);
  j["layers"] = json::array();
  for (const auto& layer : f.network.layers()) {
    json l;
    l["activation"] = ActivationName(layer.activation);
    l["weights"] = json::array();
    for (Eigen::Index r = 0; r < layer.weights.rows(); ++r) {
      const Eigen::VectorXd row = layer.weights.row(r).transpose();
      l["weights"].push_back(ToVector(row));
    }
    l["bias"] = ToVector(layer.bias);
    j["layers"].push_back(std::move(l));
  }
  j["output_offset"] = ToVector(f.output_offset);
  j["output_scale"] = ToVector(f.output_scale);
  j["training"] = f.training;
  return j;
}

ModelFile FromJson(const std::string& text, const std::string& where) {
  const json j = ParseJson(text, where);
  if (!j.is_object()) throw DataError(where + " is not a JSON object.");
  const json& format = Key(j, "format", where);
  if (format != kModelFormat) {
    throw DataError(where + " has format " + JsonShown(format) + ", expected \"" + kModelFormat +
                    "\" (a model file of the mlp plugin).");
  }
  const json& version = Key(j, "version", where);
  if (version != kModelFormatVersion) {
    throw DataError(where + " has format version " + JsonShown(version) +
                    ", this plugin reads version " + std::to_string(kModelFormatVersion) + ".");
  }
  OnlyKnownKeys(j,
                {"format", "version", "inputs", "delays", "targets", "outputs", "input_offset",
                 "input_scale", "layers", "output_offset", "output_scale", "training"},
                where, "the model file");
  ModelFile f;
  const std::vector<std::string> names = Strings(Key(j, "inputs", where), where, "inputs");
  const json& delays = Key(j, "delays", where);
  if (!delays.is_array() || delays.size() != names.size()) {
    Bad(where, "delays", "must list one delay per input");
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    try {
      f.inputs.push_back(ChannelRef::Parse(names[i], where + " inputs"));
    } catch (const ConfigError& e) {
      throw DataError(e.what());
    }
    if (delays[i] != f.inputs.back().delay) {
      Bad(where, "delays[" + std::to_string(i) + "]",
          "is " + JsonShown(delays[i]) + " but input " + names[i] + " has delay " +
              std::to_string(f.inputs.back().delay));
    }
  }
  f.targets = Strings(Key(j, "targets", where), where, "targets");
  f.outputs = Strings(Key(j, "outputs", where), where, "outputs");
  if (f.inputs.empty()) Bad(where, "inputs", "is empty");
  if (f.targets.empty() || f.outputs.size() != f.targets.size()) {
    Bad(where, "outputs", "must name one output per target");
  }
  const auto n_in = static_cast<Eigen::Index>(f.inputs.size());
  const auto n_out = static_cast<Eigen::Index>(f.targets.size());
  f.input_offset = Numbers(Key(j, "input_offset", where), where, "input_offset");
  f.input_scale = Numbers(Key(j, "input_scale", where), where, "input_scale");
  f.output_offset = Numbers(Key(j, "output_offset", where), where, "output_offset");
  f.output_scale = Numbers(Key(j, "output_scale", where), where, "output_scale");
  CheckSize(f.input_offset, n_in, where, "input_offset", "inputs");
  CheckSize(f.input_scale, n_in, where, "input_scale", "inputs");
  CheckSize(f.output_offset, n_out, where, "output_offset", "targets");
  CheckSize(f.output_scale, n_out, where, "output_scale", "targets");

  const json& layers = Key(j, "layers", where);
  if (!layers.is_array() || layers.empty()) Bad(where, "layers", "must be a non-empty list");
  std::vector<DenseLayer> dense;
  Eigen::Index width = n_in;
  double parameters = 0.0;
  for (std::size_t l = 0; l < layers.size(); ++l) {
    const std::string key = "layers[" + std::to_string(l) + "]";
    const json& layer = layers[l];
    if (!layer.is_object()) Bad(where, key, "must be an object");
    OnlyKnownKeys(layer, {"activation", "weights", "bias"}, where, key);
    DenseLayer d;
    d.activation =
        ActivationOf(Key(layer, "activation", where + " " + key), where, key + ".activation");
    const json& rows = Key(layer, "weights", where + " " + key);
    if (!rows.is_array() || rows.empty()) Bad(where, key + ".weights", "must be a list of rows");
    // The limits hold before the weights are allocated.
    if (rows.size() > static_cast<std::size_t>(kMaxNeurons)) {
      Bad(where, key + ".weights",
          "has " + std::to_string(rows.size()) + " rows (neurons), more than the " +
              std::to_string(kMaxNeurons) + " a layer may have");
    }
    parameters += ParameterCount(static_cast<double>(width), {static_cast<double>(rows.size())});
    if (parameters > kMaxParameters) {
      Bad(where, "layers",
          "make a network of more than " +
              std::to_string(static_cast<std::int64_t>(kMaxParameters)) +
              " parameters, the most the mlp plugin reads (" + key + " brings it to " +
              std::to_string(static_cast<std::int64_t>(parameters)) + ")");
    }
    d.weights.resize(static_cast<Eigen::Index>(rows.size()), width);
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const std::string row_key = key + ".weights[" + std::to_string(r) + "]";
      const Eigen::VectorXd row = Numbers(rows[r], where, row_key);
      if (row.size() != width) {
        Bad(where, row_key,
            "has " + std::to_string(row.size()) + " weights; the layer takes " +
                std::to_string(width) + " inputs");
      }
      d.weights.row(static_cast<Eigen::Index>(r)) = row.transpose();
    }
    d.bias = Numbers(Key(layer, "bias", where + " " + key), where, key + ".bias");
    CheckSize(d.bias, d.weights.rows(), where, key + ".bias", "neurons");
    width = d.weights.rows();
    dense.push_back(std::move(d));
  }
  if (width != n_out) {
    Bad(where, "layers",
        "end in " + std::to_string(width) + " outputs for " + std::to_string(n_out) + " targets");
  }
  if (dense.back().activation != Activation::kIdentity) {
    Bad(where, "layers", "must end in a linear (identity) output layer");
  }
  f.network.SetLayers(std::move(dense));
  const auto it = j.find("training");
  if (it != j.end()) f.training = *it;
  return f;
}

namespace {

// A text matrix: one row per line, numbers separated by blanks or commas, `%` and `#` start
// comments. Rows must have the same length.
Eigen::MatrixXd ReadMatrix(const std::filesystem::path& file, const std::string& key) {
  const std::string text = ReadTextFile(file, kMaxModelFileBytes);
  std::vector<std::vector<double>> rows;
  std::size_t line_number = 0, first_line = 0;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    start = end + 1;
    ++line_number;
    line = line.substr(0, line.find_first_of("%#"));
    for (char& c : line) {
      if (c == ',' || c == ';' || c == '\t' || c == '\r') c = ' ';
    }
    const std::vector<std::string> words = parse::Words(line);
    if (words.empty()) continue;
    std::vector<double> row;
    for (const auto& w : words) {
      const auto v = parse::Double(w);
      if (!v || !std::isfinite(*v)) {
        throw DataError(key + " '" + file.string() + "' line " + std::to_string(line_number) +
                        ": " + Quote(w) + " is not a finite number.");
      }
      row.push_back(*v);
    }
    if (!rows.empty() && row.size() != rows.front().size()) {
      throw DataError(key + " '" + file.string() + "' line " + std::to_string(line_number) + ": " +
                      std::to_string(row.size()) + " values, but line " +
                      std::to_string(first_line) + " has " + std::to_string(rows.front().size()) +
                      ".");
    }
    if (rows.empty()) first_line = line_number;
    rows.push_back(std::move(row));
  }
  if (rows.empty()) throw DataError(key + " '" + file.string() + "' holds no numbers.");
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows.size()),
                    static_cast<Eigen::Index>(rows.front().size()));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (std::size_t c = 0; c < rows[r].size(); ++c) {
      m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = rows[r][c];
    }
  }
  return m;
}

void ReadScale(const std::filesystem::path& file, const std::string& key, int count,
               Eigen::VectorXd& offset, Eigen::VectorXd& scale, bool inverse) {
  offset = Eigen::VectorXd::Zero(count);
  scale = Eigen::VectorXd::Ones(count);
  if (file.empty()) return;
  const Eigen::MatrixXd m = ReadMatrix(file, key);
  if (m.rows() != count || m.cols() != 2) {
    throw DataError(key + " '" + file.string() + "' is " + std::to_string(m.rows()) + " x " +
                    std::to_string(m.cols()) + "; expected " + std::to_string(count) +
                    " x 2 (one row per signal: mean, standard deviation).");
  }
  for (int i = 0; i < count; ++i) {
    if (!(m(i, 1) > 0.0)) {
      throw DataError(key + " '" + file.string() + "' row " + std::to_string(i + 1) +
                      ": the standard deviation " + parse::Format(m(i, 1)) + " is not positive.");
    }
    offset[i] = m(i, 0);
    scale[i] = inverse ? 1.0 / m(i, 1) : m(i, 1);
  }
}

}  // namespace

ModelFile ReadNnsysid(const std::filesystem::path& w1_file, const std::filesystem::path& w2_file,
                      const std::filesystem::path& input_scale,
                      const std::filesystem::path& output_scale, int inputs, int outputs) {
  const Eigen::MatrixXd w1 = ReadMatrix(w1_file, "nnsysid_w1");
  const Eigen::MatrixXd w2 = ReadMatrix(w2_file, "nnsysid_w2");
  if (w1.cols() != inputs + 1) {
    throw DataError("nnsysid_w1 '" + w1_file.string() + "' has " + std::to_string(w1.cols()) +
                    " columns; " + std::to_string(inputs) + " inputs and the bias make " +
                    std::to_string(inputs + 1) + ".");
  }
  if (w2.rows() != outputs || w2.cols() != w1.rows() + 1) {
    throw DataError("nnsysid_w2 '" + w2_file.string() + "' is " + std::to_string(w2.rows()) +
                    " x " + std::to_string(w2.cols()) + "; " + std::to_string(outputs) +
                    " outputs of " + std::to_string(w1.rows()) +
                    " hidden neurons and the bias "
                    "make " +
                    std::to_string(outputs) + " x " + std::to_string(w1.rows() + 1) + ".");
  }
  if (w1.rows() > kMaxNeurons ||
      ParameterCount(inputs, {static_cast<double>(w1.rows()), static_cast<double>(outputs)}) >
          kMaxParameters) {
    throw DataError("nnsysid_w1 '" + w1_file.string() + "' has " + std::to_string(w1.rows()) +
                    " hidden neurons; a layer has at most " + std::to_string(kMaxNeurons) +
                    " and a network at most " +
                    std::to_string(static_cast<std::int64_t>(kMaxParameters)) + " parameters.");
  }
  ModelFile f;
  f.network.SetLayers({{w1.leftCols(inputs), w1.col(inputs), Activation::kTanh},
                       {w2.leftCols(w1.rows()), w2.col(w1.rows()), Activation::kIdentity}});
  ReadScale(input_scale, "nnsysid_input_scale", inputs, f.input_offset, f.input_scale, true);
  ReadScale(output_scale, "nnsysid_output_scale", outputs, f.output_offset, f.output_scale, false);
  return f;
}

}  // namespace fdi::mlp
