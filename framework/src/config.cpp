#include "fdi/config.hpp"

#include <algorithm>
#include <map>
#include <sstream>

#include <boost/program_options/parsers.hpp>

#include "fdi/error.hpp"
#include "fdi/io.hpp"
#include "fdi/text.hpp"

namespace fdi {

namespace fs = std::filesystem;
namespace po = boost::program_options;

namespace {

bool ValidSectionName(std::string_view name) {
  if (name.empty() || name.front() == '.' || name.back() == '.') return false;
  return std::all_of(name.begin(), name.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-';
  });
}

bool ValidKey(std::string_view key) {
  return !key.empty() && std::all_of(key.begin(), key.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
}

std::string StripComment(std::string_view line) {
  const auto hash = line.find('#');
  return parse::Trim(line.substr(0, hash));
}

}  // namespace

Config Config::FromFile(const fs::path& file) {
  std::string text;
  try {
    text = ReadTextFile(file, kMaxFileBytes);
  } catch (const DataError& e) {
    throw ConfigError("Cannot read the config file '" + file.string() + "': " + e.what());
  }
  const fs::path dir = fs::absolute(file).parent_path();
  Config config = FromText(text, file.string(), dir);
  config.files_.insert(config.files_.begin(), file);
  return config;
}

Config Config::FromText(std::string_view text, const std::string& name, const fs::path& base_dir) {
  return FromText(text, name, base_dir, 0);
}

namespace {

// Pass 1 over INI text: our own line scan, for line numbers in messages and for errors
// Program_options reports without one.
struct ScannedText {
  std::map<std::string, std::vector<int>> key_lines;  // "section.key" -> its lines, in order
  std::map<std::string, int> section_lines;           // where each section first starts
  std::vector<std::string> section_order;
  std::string normalized;  // the text Program_options reads: headers written as [name]
};

ScannedText ScanLines(std::string_view text, const std::string& name) {
  ScannedText scan;
  std::string section;
  std::istringstream in{std::string(StripBom(text))};
  std::string raw;
  int number = 0;
  std::size_t keys = 0;
  std::map<std::string, std::size_t> section_keys;
  while (std::getline(in, raw)) {
    scan.normalized += raw + "\n";
    ++number;
    const std::string where = name + ":" + std::to_string(number);
    std::string_view content = raw;
    if (content.ends_with('\r')) content.remove_suffix(1);
    if (content.size() > Config::kMaxLineBytes) {
      throw ConfigError(where + ": the line is longer than " + ByteSize(Config::kMaxLineBytes) +
                        ", the longest line a config may have.");
    }
    if (const std::string problem = LineProblem(content); !problem.empty()) {
      throw ConfigError(where + ": the line " + problem + ".");
    }
    const std::string line = StripComment(raw);
    if (line.empty()) continue;
    if (line.front() == '[') {
      if (line.back() != ']')
        throw ConfigError(where + ": " + Quote(line) + " is missing its ']'.");
      section = parse::Trim(std::string_view(line).substr(1, line.size() - 2));
      if (!ValidSectionName(section)) {
        throw ConfigError(where + ": " + Quote(section) +
                          " is not a valid section name (letters, digits, '_', '-' and '.').");
      }
      scan.normalized.resize(scan.normalized.size() - raw.size() - 1);
      scan.normalized += "[" + section + "]\n";
      if (!scan.section_lines.contains(section)) {
        if (scan.section_order.size() == Config::kMaxSections) {
          throw ConfigError(where + ": [" + section + "] is a section beyond the " +
                            std::to_string(Config::kMaxSections) +
                            " a config file may have; split it in two (`[config] include`).");
        }
        scan.section_lines[section] = number;
        scan.section_order.push_back(section);
      }
      continue;
    }
    const auto eq = line.find('=');
    if (eq == std::string::npos) {
      throw ConfigError(where + ": " + Quote(line) +
                        " is neither a [section] nor a 'key = value' line.");
    }
    const std::string key = parse::Trim(std::string_view(line).substr(0, eq));
    if (!ValidKey(key)) {
      throw ConfigError(where + ": " + Quote(key) +
                        " is not a valid key (letters, digits, '_', '-').");
    }
    if (section.empty()) {
      throw ConfigError(where + ": key '" + key + "' stands before any [section].");
    }
    if (++section_keys[section] > Config::kMaxKeysPerSection) {
      throw ConfigError(where + ": [" + section + "] has more than " +
                        std::to_string(Config::kMaxKeysPerSection) +
                        " keys, the most a section may have.");
    }
    if (++keys > Config::kMaxKeys) {
      throw ConfigError(where + ": the config has more than " + std::to_string(Config::kMaxKeys) +
                        " keys, the most a config file may have.");
    }
    scan.key_lines[section + "." + key].push_back(number);
  }
  return scan;
}

}  // namespace

Config Config::FromText(std::string_view text, const std::string& name, const fs::path& base_dir,
                        int depth) {
  Config config;
  config.name_ = name;
  config.base_dir_ = base_dir;
  ScannedText scan = ScanLines(text, name);

  // Pass 2: Program_options parses the values; options come back in file order.
  std::istringstream stream{scan.normalized};
  po::parsed_options parsed(nullptr);
  try {
    parsed = po::parse_config_file(stream, po::options_description(), true);
  } catch (const po::error& e) {
    throw ConfigError(name + ": " + e.what() + ".");
  }
  for (const auto& name_section : scan.section_order) {
    config.Section(name_section, name + ":" + std::to_string(scan.section_lines[name_section]));
  }
  std::map<std::string, std::size_t> seen;
  for (const auto& option : parsed.options) {
    const std::string& full = option.string_key;
    // The option is the n-th line with the same full key.
    const std::size_t index = seen[full]++;
    const auto& numbers = scan.key_lines[full];
    const int line_number = index < numbers.size() ? numbers[index] : 0;
    const auto dot = full.rfind('.');
    FDI_DEMAND(dot != std::string::npos, "every key stands in a section");
    ConfigSection& s = config.Section(full.substr(0, dot), name);
    s.entries.push_back(ConfigEntry{full.substr(dot + 1),
                                    option.value.empty() ? "" : parse::Trim(option.value.front()),
                                    name + ":" + std::to_string(line_number), base_dir});
  }
  config.Include(depth);
  return config;
}

void Config::Include(int depth) {
  const ConfigSection* own = Find("config");
  if (own == nullptr) return;
  const ConfigSection section = *own;
  std::erase_if(sections_, [](const ConfigSection& s) { return s.name == "config"; });
  Reindex();
  const ConfigEntry* include = nullptr;
  std::vector<const ConfigEntry*> drops;
  for (const auto& entry : section.entries) {
    if (entry.key == "include") {
      if (include != nullptr) {
        throw ConfigError(entry.origin + ": [config] sets 'include' twice (first at " +
                          include->origin + "); a config includes one other.");
      }
      include = &entry;
    } else if (entry.key == "drop") {
      drops.push_back(&entry);
    } else {
      throw ConfigError(entry.origin + ": [config] has no key '" + entry.key +
                        "'. Its keys are: include drop.");
    }
  }
  if (include == nullptr) {
    if (!drops.empty()) {
      throw ConfigError(drops.front()->origin + ": [config] 'drop' needs 'include = FILE'.");
    }
    return;
  }
  constexpr int kMaxDepth = 16;
  if (depth >= kMaxDepth) {
    throw ConfigError(include->origin + ": [config] include = '" + include->value +
                      "': more than " + std::to_string(kMaxDepth) +
                      " nested includes (does a config include itself?).");
  }
  const fs::path file = (include->base_dir / fs::path(include->value)).lexically_normal();
  std::string text;
  try {
    text = ReadTextFile(file, kMaxFileBytes);
  } catch (const DataError& e) {
    throw ConfigError(include->origin + ": [config] include = '" + include->value +
                      "': cannot read '" + file.string() + "': " + e.what());
  }
  Config base = FromText(text, file.string(), file.parent_path(), depth + 1);
  files_.push_back(file);
  files_.insert(files_.end(), base.files_.begin(), base.files_.end());
  for (const ConfigEntry* drop : drops) {
    for (const auto& name : parse::Words(drop->value)) {
      if (base.Find(name) == nullptr) {
        throw ConfigError(drop->origin + ": [config] drop = '" + drop->value + "': '" +
                          file.string() + "' has no section [" + name + "].");
      }
      std::erase_if(base.sections_, [&](const ConfigSection& s) { return s.name == name; });
      base.Reindex();
    }
  }
  // This file's keys replace the included file's, key by key; its new sections follow.
  for (const auto& mine : sections_) {
    ConfigSection& into = base.Section(mine.name, mine.origin);
    std::erase_if(into.entries, [&](const ConfigEntry& e) {
      return std::any_of(mine.entries.begin(), mine.entries.end(),
                         [&](const ConfigEntry& m) { return m.key == e.key; });
    });
    into.entries.insert(into.entries.end(), mine.entries.begin(), mine.entries.end());
  }
  sections_ = std::move(base.sections_);
  Reindex();
}

ConfigSection& Config::Section(const std::string& name, const std::string& origin) {
  if (const auto it = index_.find(name); it != index_.end()) return sections_[it->second];
  index_.emplace(name, sections_.size());
  sections_.push_back(ConfigSection{name, origin, {}});
  return sections_.back();
}

void Config::Reindex() {
  index_.clear();
  for (std::size_t i = 0; i < sections_.size(); ++i) index_.emplace(sections_[i].name, i);
}

Config::Config(std::string name, fs::path base_dir)
    : name_(std::move(name)), base_dir_(std::move(base_dir)) {}

namespace {

// A value given in code or on the command line keeps the rules of a value in an INI line, so the
// resolved config saved with a run reads back.
void CheckValue(std::string_view value, const std::string& origin) {
  if (value.size() > Config::kMaxLineBytes) {
    throw ConfigError(origin + ": the value is longer than " + ByteSize(Config::kMaxLineBytes) +
                      ", the longest line a config may have.");
  }
  if (const std::string problem = LineProblem(value); !problem.empty()) {
    throw ConfigError(origin + ": the value " + problem + ".");
  }
}

}  // namespace

Config& Config::Add(std::string_view section, std::string_view key, std::string_view value) {
  const std::string name(section);
  const std::string origin = name_ + ":" + Printable(name) + "." + Printable(key);
  if (!ValidSectionName(name)) {
    throw ConfigError(origin + ": " + Quote(name) +
                      " is not a valid section name (letters, digits, '_', '-' and '.').");
  }
  if (!ValidKey(std::string(key))) {
    throw ConfigError(origin + ": " + Quote(key) +
                      " is not a valid key (letters, digits, '_', '-').");
  }
  CheckValue(value, origin);
  if (value.find('#') != std::string_view::npos) {
    throw ConfigError(origin + ": a value cannot hold '#', which starts a comment in an INI file.");
  }
  Section(name, name_ + ":" + name)
      .entries.push_back(ConfigEntry{std::string(key), parse::Trim(value), origin, base_dir_});
  return *this;
}

void Config::Override(std::string_view assignment) {
  Override(assignment, fs::current_path(), "--set " + Printable(std::string(assignment)));
}

void Config::Override(std::string_view assignment, const fs::path& base_dir,
                      const std::string& origin) {
  const std::string text(assignment);
  const auto eq = text.find('=');
  CheckValue(text, origin);
  if (eq == std::string::npos) {
    throw ConfigError(origin + ": expected section.key=value, for example --set run.seed=3.");
  }
  const std::string full = parse::Trim(std::string_view(text).substr(0, eq));
  const auto dot = full.rfind('.');
  if (dot == std::string::npos || !ValidSectionName(full.substr(0, dot)) ||
      !ValidKey(full.substr(dot + 1))) {
    throw ConfigError(origin + ": " + Quote(full) +
                      " is not section.key (for example model.speed.hidden).");
  }
  const std::string key = full.substr(dot + 1);
  if (text.find('#', eq) != std::string::npos) {
    throw ConfigError(origin + ": a value cannot hold '#', which starts a comment in an INI file.");
  }
  ConfigSection& s = Section(full.substr(0, dot), origin);
  std::erase_if(s.entries, [&](const ConfigEntry& e) { return e.key == key; });
  s.entries.push_back(
      ConfigEntry{key, parse::Trim(std::string_view(text).substr(eq + 1)), origin, base_dir});
}

const ConfigSection* Config::Find(std::string_view section) const {
  const auto it = index_.find(section);
  return it == index_.end() ? nullptr : &sections_[it->second];
}

std::vector<std::string> Config::SectionsWithPrefix(std::string_view prefix) const {
  std::vector<std::string> names;
  for (const auto& s : sections_) {
    if (s.name.size() > prefix.size() + 1 && s.name.starts_with(prefix) &&
        s.name[prefix.size()] == '.') {
      names.push_back(s.name);
    }
  }
  return names;
}

std::string Config::Value(std::string_view section, std::string_view key) const {
  const ConfigSection* s = Find(section);
  if (s == nullptr) return "";
  for (auto it = s->entries.rbegin(); it != s->entries.rend(); ++it) {
    if (it->key == key) return it->value;
  }
  return "";
}

std::string Config::Origin(std::string_view section) const {
  const ConfigSection* s = Find(section);
  return s == nullptr ? name_ : s->origin;
}

Params Resolve(const Config& config, std::string_view section, const ParamSchema& schema,
               const std::string& plugin, const std::vector<std::string>& framework_keys) {
  const ConfigSection* s = config.Find(section);
  const std::string name(section);
  const std::string who = SectionLabel(name, plugin);
  std::map<std::string, std::vector<std::string>> values;
  std::map<std::string, std::string> first_origin;
  if (s != nullptr) {
    for (const auto& entry : s->entries) {
      if (std::find(framework_keys.begin(), framework_keys.end(), entry.key) !=
          framework_keys.end()) {
        continue;
      }
      const ParamSpec* spec = schema.Find(entry.key);
      if (spec == nullptr) {
        std::string message = entry.origin + ": " + who + " has no key '" + entry.key + "'";
        const std::string suggestion = schema.Suggest(entry.key);
        if (!suggestion.empty()) {
          message += "; did you mean '" + suggestion + "'?";
        } else {
          message += ". Its keys are:";
          for (const auto& k : framework_keys) message += " " + k;
          for (const auto& sp : schema.specs()) message += " " + sp.name();
          message += ".";
        }
        throw ConfigError(message);
      }
      if (values.contains(entry.key) && !spec->repeatable()) {
        throw ConfigError(entry.origin + ": " + who + " sets key '" + entry.key +
                          "' twice (first at " + first_origin[entry.key] + ").");
      }
      const std::string problem = spec->Check(entry.value);
      if (!problem.empty()) {
        throw ConfigError(entry.origin + ": " + who + " key '" + entry.key +
                          "' = " + Quote(entry.value) + " is not valid: expected " + problem + ".");
      }
      std::string value = entry.value;
      if (spec->type() == ParamType::kPath) {
        value = (entry.base_dir / fs::path(value)).lexically_normal().string();
      }
      values[entry.key].push_back(std::move(value));
      first_origin.emplace(entry.key, entry.origin);
    }
  }
  for (const auto& spec : schema.specs()) {
    if (values.contains(spec.name())) continue;
    if (spec.default_value()) {
      std::string value = *spec.default_value();
      if (spec.type() == ParamType::kPath && !value.empty()) {
        value = (config.base_dir() / fs::path(value)).lexically_normal().string();
      }
      values[spec.name()] = {value};
    } else if (spec.required()) {
      throw ConfigError(config.Origin(section) + ": " + who + " needs key '" + spec.name() + "' (" +
                        spec.help() + ").");
    }
  }
  return Params(name, plugin, &schema, std::move(values));
}

std::string ToIni(const std::vector<Params>& sections) {
  std::string text;
  for (const auto& params : sections) {
    if (!text.empty()) text += "\n";
    text += "[" + params.section() + "]\n";
    if (!params.plugin().empty()) text += "plugin = " + params.plugin() + "\n";
    for (const auto& [key, values] : params.values()) {
      // An empty value is the default of a key that was not set: leave it out, as the user did.
      for (const auto& value : values) {
        if (!value.empty()) text += key + " = " + value + "\n";
      }
    }
  }
  return text;
}

}  // namespace fdi
