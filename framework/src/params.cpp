#include "fdi/params.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "fdi/error.hpp"

namespace fdi {

std::string SectionLabel(std::string_view section, std::string_view plugin) {
  std::string label = "[" + std::string(section) + "]";
  if (!plugin.empty()) label += " (plugin " + std::string(plugin) + ")";
  return label;
}

const char* ParamTypeName(ParamType type) {
  switch (type) {
    case ParamType::kDouble: return "number";
    case ParamType::kInt: return "integer";
    case ParamType::kBool: return "bool";
    case ParamType::kString: return "string";
    case ParamType::kList: return "list";
    case ParamType::kPath: return "path";
  }
  return "?";
}

namespace parse {

std::string Trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r\n");
  return std::string(text.substr(first, last - first + 1));
}

std::optional<double> Double(std::string_view text) {
  const std::string t = Trim(text);
  if (t.empty()) return std::nullopt;
  const char* begin = t.data();
  if (*begin == '+' && ++begin != t.data() + t.size() && (*begin == '-' || *begin == '+')) {
    return std::nullopt;
  }
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(begin, t.data() + t.size(), value);
  if (ptr != t.data() + t.size()) return std::nullopt;
  if (ec == std::errc::result_out_of_range) {
    // Too small for a double reads as the nearest one (0 or subnormal), as the CSV reader reads
    // it, so a range check names it; too large is no number.
    value = std::strtod(t.c_str(), nullptr);
  } else if (ec != std::errc()) {
    return std::nullopt;
  }
  if (!std::isfinite(value)) return std::nullopt;
  return value;
}

std::optional<std::int64_t> Int(std::string_view text) {
  const std::string t = Trim(text);
  if (t.empty()) return std::nullopt;
  const char* begin = t.data();
  if (*begin == '+' && ++begin != t.data() + t.size() && (*begin == '-' || *begin == '+')) {
    return std::nullopt;
  }
  std::int64_t value = 0;
  const auto [ptr, ec] = std::from_chars(begin, t.data() + t.size(), value);
  if (ec != std::errc() || ptr != t.data() + t.size()) return std::nullopt;
  return value;
}

std::optional<bool> Bool(std::string_view text) {
  const std::string t = Trim(text);
  if (t == "true" || t == "on" || t == "yes" || t == "1") return true;
  if (t == "false" || t == "off" || t == "no" || t == "0") return false;
  return std::nullopt;
}

std::vector<std::string> Words(std::string_view text) {
  std::vector<std::string> words;
  std::istringstream in{std::string(text)};
  std::string word;
  while (in >> word) words.push_back(word);
  return words;
}

std::size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string Format(double value) {
  char buffer[32];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  FDI_DEMAND(ec == std::errc(), "to_chars of a double fits 32 characters");
  return std::string(buffer, ptr);
}

}  // namespace parse

ParamSpec::ParamSpec(std::string name, ParamType type, std::optional<std::string> default_value,
                     bool required, std::string unit, std::string help)
    : name_(std::move(name)),
      type_(type),
      default_value_(std::move(default_value)),
      required_(required),
      unit_(std::move(unit)),
      help_(std::move(help)) {}

ParamSpec& ParamSpec::Min(double value) {
  min_ = value;
  return *this;
}
ParamSpec& ParamSpec::Max(double value) {
  max_ = value;
  return *this;
}
ParamSpec& ParamSpec::Choices(std::vector<std::string> choices) {
  choices_ = std::move(choices);
  return *this;
}
ParamSpec& ParamSpec::Repeatable() {
  repeatable_ = true;
  return *this;
}

std::string ParamSpec::Expected() const {
  std::string text;
  switch (type_) {
    case ParamType::kDouble: text = "a number"; break;
    case ParamType::kInt: text = "an integer"; break;
    case ParamType::kBool: text = "true or false"; break;
    case ParamType::kString: text = "a word"; break;
    case ParamType::kList: text = "a list of words"; break;
    case ParamType::kPath: text = "a file path"; break;
  }
  if (!choices_.empty()) {
    text = "one of:";
    for (const auto& c : choices_) text += " " + c;
  }
  const bool has_min = std::isfinite(min_);
  const bool has_max = std::isfinite(max_);
  if (has_min && has_max) {
    text += " in [" + parse::Format(min_) + ", " + parse::Format(max_) + "]";
  } else if (has_min) {
    text += " >= " + parse::Format(min_);
  } else if (has_max) {
    text += " <= " + parse::Format(max_);
  }
  return text;
}

std::string ParamSpec::Check(std::string_view value) const {
  double number = 0.0;
  switch (type_) {
    case ParamType::kDouble: {
      const auto v = parse::Double(value);
      if (!v) return Expected();
      number = *v;
      break;
    }
    case ParamType::kInt: {
      const auto v = parse::Int(value);
      if (!v) return Expected();
      number = static_cast<double>(*v);
      break;
    }
    case ParamType::kBool: return parse::Bool(value) ? "" : Expected();
    case ParamType::kString: {
      const std::string t = parse::Trim(value);
      if (t.empty()) return Expected();
      if (!choices_.empty() && std::find(choices_.begin(), choices_.end(), t) == choices_.end()) {
        return Expected();
      }
      return "";
    }
    case ParamType::kList: return "";
    case ParamType::kPath: return parse::Trim(value).empty() ? Expected() : "";
  }
  if (number < min_ || number > max_) return Expected();
  return "";
}

ParamSpec& ParamSchema::Push(ParamSpec spec) {
  FDI_DEMAND(Find(spec.name()) == nullptr, "a parameter is declared once");
  FDI_DEMAND(spec.name().find_first_of(". =[]") == std::string::npos,
             "parameter names are plain words");
  specs_.push_back(std::move(spec));
  return specs_.back();
}

ParamSpec& ParamSchema::Add(std::string name, double default_value, std::string unit,
                            std::string help) {
  return Push(ParamSpec(std::move(name), ParamType::kDouble, parse::Format(default_value), false,
                        std::move(unit), std::move(help)));
}
ParamSpec& ParamSchema::Add(std::string name, int default_value, std::string unit,
                            std::string help) {
  return Push(ParamSpec(std::move(name), ParamType::kInt, std::to_string(default_value), false,
                        std::move(unit), std::move(help)));
}
ParamSpec& ParamSchema::Add(std::string name, bool default_value, std::string unit,
                            std::string help) {
  return Push(ParamSpec(std::move(name), ParamType::kBool, default_value ? "true" : "false", false,
                        std::move(unit), std::move(help)));
}
ParamSpec& ParamSchema::Add(std::string name, const char* default_value, std::string unit,
                            std::string help) {
  return Push(ParamSpec(std::move(name), ParamType::kString, std::string(default_value), false,
                        std::move(unit), std::move(help)));
}
ParamSpec& ParamSchema::Add(std::string name, ParamType type, std::string default_value,
                            std::string unit, std::string help) {
  return Push(ParamSpec(std::move(name), type, std::move(default_value), false, std::move(unit),
                        std::move(help)));
}
ParamSpec& ParamSchema::Required(std::string name, ParamType type, std::string unit,
                                 std::string help) {
  return Push(
      ParamSpec(std::move(name), type, std::nullopt, true, std::move(unit), std::move(help)));
}
ParamSpec& ParamSchema::Optional(std::string name, ParamType type, std::string unit,
                                 std::string help) {
  return Push(
      ParamSpec(std::move(name), type, std::nullopt, false, std::move(unit), std::move(help)));
}

const ParamSpec* ParamSchema::Find(std::string_view name) const {
  for (const auto& spec : specs_) {
    if (spec.name() == name) return &spec;
  }
  return nullptr;
}

std::string ParamSchema::Suggest(std::string_view unknown) const {
  std::string best;
  std::size_t best_distance = 0;
  for (const auto& spec : specs_) {
    const std::size_t d = parse::EditDistance(unknown, spec.name());
    if (best.empty() || d < best_distance) {
      best = spec.name();
      best_distance = d;
    }
  }
  // Only suggest when the names are close: at most a third of the longer name differs.
  const std::size_t longest = std::max(unknown.size(), best.size());
  if (best.empty() || best_distance * 3 > longest + 1) return "";
  return best;
}

Params::Params(std::string section, std::string plugin, const ParamSchema* schema,
               std::map<std::string, std::vector<std::string>> values)
    : section_(std::move(section)),
      plugin_(std::move(plugin)),
      schema_(schema),
      values_(std::move(values)) {}

bool Params::Has(std::string_view name) const {
  const auto it = values_.find(std::string(name));
  return it != values_.end() && !it->second.empty();
}

const std::vector<std::string>& Params::Raw(std::string_view name, ParamType expected) const {
  FDI_DEMAND(schema_ != nullptr, "Params are resolved against a schema");
  const ParamSpec* spec = schema_->Find(name);
  FDI_DEMAND(spec != nullptr, "a plugin reads only parameters it declared");
  FDI_DEMAND(spec->type() == expected, "a parameter is read with its declared type");
  const auto it = values_.find(std::string(name));
  FDI_DEMAND(it != values_.end() && !it->second.empty(),
             "an optional parameter is read only after Has() says it is set");
  return it->second;
}

double Params::GetDouble(std::string_view name) const {
  return *parse::Double(Raw(name, ParamType::kDouble).back());
}
std::int64_t Params::GetInt(std::string_view name) const {
  return *parse::Int(Raw(name, ParamType::kInt).back());
}
bool Params::GetBool(std::string_view name) const {
  return *parse::Bool(Raw(name, ParamType::kBool).back());
}
const std::string& Params::GetString(std::string_view name) const {
  return Raw(name, ParamType::kString).back();
}
std::vector<std::string> Params::GetList(std::string_view name) const {
  return parse::Words(Raw(name, ParamType::kList).back());
}
std::filesystem::path Params::GetPath(std::string_view name) const {
  return Raw(name, ParamType::kPath).back();
}
std::vector<std::pair<std::string, std::filesystem::path>> Params::Paths() const {
  std::vector<std::pair<std::string, std::filesystem::path>> paths;
  if (schema_ == nullptr) return paths;
  for (const auto& [key, values] : values_) {
    const ParamSpec* spec = schema_->Find(key);
    if (spec == nullptr || spec->type() != ParamType::kPath) continue;
    for (const auto& value : values) {
      if (!value.empty()) paths.emplace_back(key, value);
    }
  }
  return paths;
}

const std::vector<std::string>& Params::GetAll(std::string_view name) const {
  FDI_DEMAND(schema_ != nullptr && schema_->Find(name) != nullptr,
             "a plugin reads only parameters it declared");
  static const std::vector<std::string> kNone;
  const auto it = values_.find(std::string(name));
  return it == values_.end() ? kNone : it->second;
}

}  // namespace fdi
