#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "fdi/export.hpp"

namespace fdi {

/// The types a parameter can have. A `kList` value is a whitespace-separated list of words
/// (`inputs = theta_m Y_m U_m[-25]`); a `kPath` value is resolved against the folder of the
/// config file that set it.
enum class ParamType { kDouble, kInt, kBool, kString, kList, kPath };

FDI_EXPORT const char* ParamTypeName(ParamType type);

/// One declared parameter: name, type, default, unit and help. The declaration is the schema:
/// it drives validation, defaults, `fdi plugins NAME` and the resolved config of every run.
class FDI_EXPORT ParamSpec {
 public:
  ParamSpec(std::string name, ParamType type, std::optional<std::string> default_value,
            bool required, std::string unit, std::string help);

  /// Inclusive range for numeric parameters.
  ParamSpec& Min(double value);
  ParamSpec& Max(double value);
  /// The allowed words of a string parameter.
  ParamSpec& Choices(std::vector<std::string> choices);
  /// The key may be given several times; the values are collected in order.
  ParamSpec& Repeatable();

  const std::string& name() const { return name_; }
  ParamType type() const { return type_; }
  const std::optional<std::string>& default_value() const { return default_value_; }
  bool required() const { return required_; }
  const std::string& unit() const { return unit_; }
  const std::string& help() const { return help_; }
  double min() const { return min_; }
  double max() const { return max_; }
  const std::vector<std::string>& choices() const { return choices_; }
  bool repeatable() const { return repeatable_; }

  /// Checks one textual value against type, range and choices; returns an empty string when
  /// valid, otherwise what was expected ("a number", "one of: offset, loss", ...).
  std::string Check(std::string_view value) const;
  /// A one-line description of type, range and choices, for help and error messages.
  std::string Expected() const;

 private:
  std::string name_;
  ParamType type_;
  std::optional<std::string> default_value_;
  bool required_;
  std::string unit_;
  std::string help_;
  double min_ = -std::numeric_limits<double>::infinity();
  double max_ = std::numeric_limits<double>::infinity();
  std::vector<std::string> choices_;
  bool repeatable_ = false;
};

/// The parameters of one plugin (or framework section), declared once. From
/// examples/out_of_tree_plugin/level_alarm.cpp:
///
///   static void DeclareParams(fdi::ParamSchema& s) {
///     s.Required("input", fdi::ParamType::kString, "", "The channel watched");
///     s.Add("center", 0.0, "input unit", "The level the channel should stay near");
///     s.Add("limit", 1.0, "input unit", "Active while |input - center| exceeds this").Min(0.0);
///   }
class FDI_EXPORT ParamSchema {
 public:
  ParamSpec& Add(std::string name, double default_value, std::string unit, std::string help);
  ParamSpec& Add(std::string name, int default_value, std::string unit, std::string help);
  ParamSpec& Add(std::string name, bool default_value, std::string unit, std::string help);
  ParamSpec& Add(std::string name, const char* default_value, std::string unit, std::string help);
  ParamSpec& Add(std::string name, ParamType type, std::string default_value, std::string unit,
                 std::string help);
  /// A parameter the config must set.
  ParamSpec& Required(std::string name, ParamType type, std::string unit, std::string help);
  /// A parameter without default: `Params::Has` tells whether it was set.
  ParamSpec& Optional(std::string name, ParamType type, std::string unit, std::string help);

  const std::vector<ParamSpec>& specs() const { return specs_; }
  const ParamSpec* Find(std::string_view name) const;
  /// The declared name nearest to `unknown` (edit distance), or "" when none is close.
  std::string Suggest(std::string_view unknown) const;

 private:
  ParamSpec& Push(ParamSpec spec);
  std::vector<ParamSpec> specs_;
};

/// How messages name a configured section: "[section] (plugin name)", or "[section]" when
/// `plugin` is empty (a framework section).
FDI_EXPORT std::string SectionLabel(std::string_view section, std::string_view plugin);

/// Read-only view of one section's resolved parameters, as a plugin sees them. Values were
/// validated against the schema before the plugin was created, so the getters do not fail on
/// declared keys; asking for an undeclared key is a programming error and aborts.
class FDI_EXPORT Params {
 public:
  Params() = default;
  Params(std::string section, std::string plugin, const ParamSchema* schema,
         std::map<std::string, std::vector<std::string>> values);

  /// The section this instance was configured in, e.g. "threshold.speed".
  const std::string& section() const { return section_; }
  const std::string& plugin() const { return plugin_; }

  bool Has(std::string_view name) const;
  double GetDouble(std::string_view name) const;
  std::int64_t GetInt(std::string_view name) const;
  bool GetBool(std::string_view name) const;
  const std::string& GetString(std::string_view name) const;
  std::vector<std::string> GetList(std::string_view name) const;
  std::filesystem::path GetPath(std::string_view name) const;
  /// Every value of a repeatable key, in the order given.
  const std::vector<std::string>& GetAll(std::string_view name) const;

  /// Every file path the section sets (the values of its `path` keys), each with the key that
  /// sets it.
  std::vector<std::pair<std::string, std::filesystem::path>> Paths() const;
  /// The resolved key/value pairs (defaults included), by key.
  const std::map<std::string, std::vector<std::string>>& values() const { return values_; }

 private:
  const std::vector<std::string>& Raw(std::string_view name, ParamType expected) const;

  std::string section_;
  std::string plugin_;
  const ParamSchema* schema_ = nullptr;
  std::map<std::string, std::vector<std::string>> values_;
};

/// Parsers shared by the config layer and plugins (scenario files, lists).
namespace parse {
FDI_EXPORT std::optional<double> Double(std::string_view text);
FDI_EXPORT std::optional<std::int64_t> Int(std::string_view text);
FDI_EXPORT std::optional<bool> Bool(std::string_view text);
FDI_EXPORT std::vector<std::string> Words(std::string_view text);
FDI_EXPORT std::string Trim(std::string_view text);
/// Levenshtein distance, for "did you mean" suggestions.
FDI_EXPORT std::size_t EditDistance(std::string_view a, std::string_view b);
/// Shortest text that reads back to the same double.
FDI_EXPORT std::string Format(double value);
}  // namespace parse

}  // namespace fdi
