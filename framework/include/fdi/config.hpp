#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "fdi/export.hpp"
#include "fdi/params.hpp"

namespace fdi {

/// One `key = value` line of a config, with where it came from.
struct ConfigEntry {
  std::string key;
  std::string value;
  std::string origin;              // "chain.ini:12" or "--set model.speed.hidden=20"
  std::filesystem::path base_dir;  // relative paths in the value are taken from here
};

struct ConfigSection {
  std::string name;
  std::string origin;
  std::vector<ConfigEntry> entries;
};

/// An INI config read with Boost.Program_options: one section per stage instance (`[model.speed]`),
/// `plugin =` plus that plugin's parameters; framework sections `[run]`, `[train]`, `[test.*]`,
/// `[data.*]`. Keep it syntax-only: what keys mean is checked by Resolve against a schema.
///
/// `[config] include = FILE` builds on another config: its sections come first, `drop = SECTION
/// ...` removes some of them, and each key this file sets replaces that key of the included
/// section (a repeatable key's values all at once); this file's other sections are added.
/// Relative paths keep the folder of the file they are written in.
class FDI_EXPORT Config {
 public:
  /// Limits of a config file (docs/input-formats.md): its size, a line (a `--set` value too), its
  /// sections, a section's keys and all its keys. An include nests at most 16 deep.
  static constexpr std::uint64_t kMaxFileBytes = std::uint64_t{16} << 20;
  static constexpr std::size_t kMaxLineBytes = std::size_t{64} << 10;
  static constexpr std::size_t kMaxSections = 1000;
  static constexpr std::size_t kMaxKeysPerSection = 10000;
  static constexpr std::size_t kMaxKeys = 100000;

  Config() = default;
  /// An empty config, to be written in code with Add: `name` stands for it in messages, and
  /// relative paths in its values are taken from `base_dir`.
  Config(std::string name, std::filesystem::path base_dir);

  /// Reads a file; a line that is neither `[section]`, `key = value`, blank nor a `#` comment, a
  /// key outside any section, a malformed section name, a line that is not UTF-8 text without
  /// control characters (a tab is fine; a leading byte order mark is skipped), or a limit passed
  /// is a ConfigError naming file and line.
  static Config FromFile(const std::filesystem::path& file);
  static Config FromText(std::string_view text, const std::string& name,
                         const std::filesystem::path& base_dir);

  /// Appends `key = value` to `section` (created when absent), checked as an INI line is: the
  /// section name, the key, and no '#' in the value. A repeatable key takes one value per call.
  /// Messages name it "NAME:section.key". INI text is one way to write a config, this is another:
  /// Chain::Build checks both alike.
  Config& Add(std::string_view section, std::string_view key, std::string_view value);

  /// Applies `section.key=value` (from `--set`); the section is created when absent. A repeatable
  /// key's values are replaced, not appended. A relative path in the value is taken from the
  /// current folder.
  void Override(std::string_view assignment);
  /// The same, a relative path taken from `base_dir`, messages naming `origin`.
  void Override(std::string_view assignment, const std::filesystem::path& base_dir,
                const std::string& origin);

  const std::string& name() const { return name_; }
  const std::filesystem::path& base_dir() const { return base_dir_; }
  const std::vector<ConfigSection>& sections() const { return sections_; }
  const ConfigSection* Find(std::string_view section) const;
  /// The sections named `prefix.NAME`, in file order.
  std::vector<std::string> SectionsWithPrefix(std::string_view prefix) const;
  /// The value of `key` in `section`, or "" (for `plugin =`, read before the schema is known).
  std::string Value(std::string_view section, std::string_view key) const;
  /// Where `[section]` starts ("chain.ini:3"), or the config's name.
  std::string Origin(std::string_view section) const;
  /// The files the config was read from: the file itself, then each file it includes (none for
  /// a config written in code).
  const std::vector<std::filesystem::path>& files() const { return files_; }

 private:
  static Config FromText(std::string_view text, const std::string& name,
                         const std::filesystem::path& base_dir, int depth);
  // Applies and removes the [config] section (include, drop).
  void Include(int depth);
  ConfigSection& Section(const std::string& name, const std::string& origin);
  // Rebuilds index_ after sections_ changed other than through Section.
  void Reindex();

  std::string name_;
  std::filesystem::path base_dir_;
  std::vector<ConfigSection> sections_;
  std::map<std::string, std::size_t, std::less<>> index_;  // section name -> position
  std::vector<std::filesystem::path> files_;
};

/// Checks one section against a schema and fills defaults: an unknown key is an error naming
/// the section and suggesting the nearest known key; a bad value names key, value and what was
/// expected; a missing required key is named with its help. Keys in `framework_keys` (such as
/// `plugin`) are read by the framework, not the plugin, and skipped. Paths are made absolute.
FDI_EXPORT Params Resolve(const Config& config, std::string_view section, const ParamSchema& schema,
                          const std::string& plugin,
                          const std::vector<std::string>& framework_keys = {"plugin"});

/// Writes resolved sections back as INI text (the resolved config saved beside every result).
FDI_EXPORT std::string ToIni(const std::vector<Params>& sections);

}  // namespace fdi
