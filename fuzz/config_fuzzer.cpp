// Feeds INI text to fdi::Config::FromText, then its lines to Config::Override (as `--set` would)
// and every section to Resolve against a schema of every parameter type, and writes the resolved
// sections back with ToIni. Includes resolve in a folder of this process holding a few configs
// of its own (INCLUDE_FILES); an input naming any other file is not run.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "fdi/config.hpp"
#include "fdi/error.hpp"
#include "fdi/params.hpp"
#include "fuzz/fuzz_support.hpp"

namespace {

namespace fs = std::filesystem;

// The configs an input may include, by file name.
struct IncludeFile {
  const char* name;
  const char* text;
};
constexpr IncludeFile kIncludeFiles[] = {
    {"base.ini",
     "[run]\nseed = 1\nduration = 100\n"
     "[plant]\nplugin = ship_propulsion\nscenario = scenario.ini\n"
     "[model.speed]\nplugin = mlp\ninputs = theta_m Y_m U_m[-25]\nhidden = 20\n"
     "[test.one]\nscenario = one.ini\n"},
    {"layer.ini",
     "[config]\ninclude = base.ini\ndrop = test.one\n"
     "[model.speed]\nhidden = 5 # fewer\n[data.train]\nfile = train.csv\n"},
    {"loop.ini", "[config]\ninclude = loop.ini\n"},
    {"broken.ini", "[run\nseed = 1\n"},
    {"empty.ini", ""},
};

// A folder of this process with the include files, removed at exit.
const fs::path& IncludeDir() {
  static const fs::path dir = [] {
    std::string name = fdi::fuzz::TempTemplate("config");
    if (mkdtemp(name.data()) == nullptr) {
      std::perror("mkdtemp");
      std::abort();
    }
    for (const IncludeFile& f : kIncludeFiles) {
      std::FILE* out = std::fopen((fs::path(name) / f.name).c_str(), "wb");
      if (out == nullptr || std::fputs(f.text, out) < 0 || std::fclose(out) != 0) std::abort();
    }
    return fs::path(name);
  }();
  // Registered once `dir` is built, so it runs before `dir` is destroyed.
  [[maybe_unused]] static const int cleanup = std::atexit([] {
    std::error_code ignored;
    fs::remove_all(dir, ignored);
  });
  return dir;
}

// True when every `include =` line names a file in the include folder: a plain file name,
// without '/' nor "..". Conservative: any line whose key is `include` counts, in any section.
bool IncludesStayInside(std::string_view text) {
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(start, end - start);
    start = end + 1;
    const auto eq = line.find('=');
    if (eq == std::string_view::npos) continue;
    if (fdi::parse::Trim(line.substr(0, eq)) != "include") continue;
    const std::string value = fdi::parse::Trim(line.substr(eq + 1, line.find('#') - eq - 1));
    if (value.find("..") != std::string::npos) return false;
    for (const char c : value) {
      const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                         (c >= '0' && c <= '9') || c == '_' || c == '-' || c == '.';
      if (!plain) return false;
    }
  }
  return true;
}

// A key of every type; one repeatable, one optional, one required.
const fdi::ParamSchema& Schema() {
  static const fdi::ParamSchema schema = [] {
    fdi::ParamSchema s;
    s.Add("seed", 1, "", "An integer").Min(0);
    s.Add("duration", 100.0, "s", "A number").Min(0).Max(1e9);
    s.Add("verbose", false, "", "A switch");
    s.Add("mode", "fast", "", "A choice").Choices({"fast", "exact"});
    s.Add("inputs", fdi::ParamType::kList, "a b", "", "A list");
    s.Add("file", fdi::ParamType::kPath, "data/model.json", "", "A path");
    s.Add("gate", fdi::ParamType::kString, "none", "", "Repeatable").Repeatable();
    s.Optional("note", fdi::ParamType::kString, "", "Optional");
    s.Required("plugin_name", fdi::ParamType::kString, "", "Required");
    return s;
  }();
  return schema;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  if (!IncludesStayInside(text)) return -1;
  fdi::Config config("fuzz.ini", IncludeDir());
  try {
    config = fdi::Config::FromText(text, "fuzz.ini", IncludeDir());
  } catch (const fdi::Error&) {
  }
  // The first lines, each as a --set assignment.
  std::size_t start = 0;
  for (int n = 0; n < 4 && start < text.size(); ++n) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    try {
      config.Override(text.substr(start, end - start));
    } catch (const fdi::Error&) {
    }
    start = end + 1;
  }
  std::vector<fdi::Params> resolved;
  for (const auto& section : config.sections()) {
    (void)config.Origin(section.name);
    (void)config.Value(section.name, "plugin");
    try {
      resolved.push_back(fdi::Resolve(config, section.name, Schema(), "fuzz"));
    } catch (const fdi::Error&) {
    }
  }
  (void)config.SectionsWithPrefix("model");
  (void)fdi::ToIni(resolved);
  return 0;
}
