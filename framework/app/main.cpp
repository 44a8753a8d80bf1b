// The `fdi` command: plugins, check, simulate, train, run, bench.
// Exit status: 0 success, 2 bad usage or config, 1 a failure while running.

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <boost/program_options.hpp>

#include "fdi/chain.hpp"
#include "fdi/config.hpp"
#include "fdi/error.hpp"
#include "fdi/loader.hpp"
#include "fdi/run.hpp"

namespace fs = std::filesystem;
namespace po = boost::program_options;

namespace {

constexpr int kOk = 0;
constexpr int kFailed = 1;
constexpr int kBadUsage = 2;

const char* const kUsage = R"(fdi: fault detection and isolation with neural networks

usage: fdi COMMAND [OPTIONS]

commands:
  plugins [NAME]          list the plugins found (role, version, description), or describe
                          one plugin's parameters (default, unit, help)
  check CONFIG            load and wire the chain, report problems, run nothing
  simulate CONFIG         run the plant alone; write its channels to a CSV file
  train CONFIG            train the chain's models on the [train] data, save them, calibrate
  run CONFIG              run the whole chain; write traces, events and a summary
  bench CONFIG...         run chains over several seeds; print one comparison table

`fdi COMMAND --help` describes a command's options. Exit status: 0 success, 2 bad usage or
config, 1 a failure while running.
)";

// Options every command that reads a config takes.
po::options_description CommonOptions() {
  po::options_description options("options");
  options.add_options()("help,h", "describe this command")(
      "plugin-path", po::value<std::vector<std::string>>()->composing(),
      "folder(s) searched first for plugins (':'-separated, repeatable)")(
      "set", po::value<std::vector<std::string>>()->composing(),
      "override a config key: --set section.key=value (repeatable)");
  return options;
}

struct Parsed {
  po::variables_map vm;
  bool help = false;
};

Parsed Parse(const std::vector<std::string>& args, const po::options_description& options,
             const po::positional_options_description& positional) {
  Parsed parsed;
  po::store(po::command_line_parser(args).options(options).positional(positional).run(), parsed.vm);
  po::notify(parsed.vm);
  parsed.help = parsed.vm.count("help") > 0;
  return parsed;
}

std::vector<std::string> Strings(const po::variables_map& vm, const char* key) {
  return vm.count(key) ? vm[key].as<std::vector<std::string>>() : std::vector<std::string>{};
}

fdi::Config LoadConfig(const po::variables_map& vm, const std::string& file) {
  fdi::Config config = fdi::Config::FromFile(file);
  for (const auto& assignment : Strings(vm, "set")) config.Override(assignment);
  return config;
}

void PrintHelp(const char* synopsis, const char* text, const po::options_description& options) {
  std::cout << "usage: " << synopsis << "\n\n" << text << "\n\n" << options << "\n";
}

int Plugins(const std::vector<std::string>& args) {
  auto options = CommonOptions();
  po::positional_options_description positional;
  positional.add("name", 1);
  options.add_options()("name", po::value<std::string>(), "plugin to describe");
  const Parsed p = Parse(args, options, positional);
  if (p.help) {
    PrintHelp("fdi plugins [NAME] [--plugin-path DIR]",
              "Lists every plugin on the search path with its role, version and description; with "
              "NAME, prints that plugin's parameters with default, unit and help.",
              options);
    return kOk;
  }
  const fdi::PluginLoader loader(Strings(p.vm, "plugin-path"));
  if (p.vm.count("name")) {
    const auto plugin = loader.Open(p.vm["name"].as<std::string>());
    std::cout << plugin->name() << " " << plugin->version() << " (" << fdi::RoleName(plugin->role())
              << ")\n  " << plugin->description() << "\n  " << plugin->file().string()
              << "\n\nparameters:\n";
    std::cout << "| key | type | default | unit | help |\n| --- | --- | --- | --- | --- |\n";
    std::cout << "| plugin | word | (required) | | " << plugin->name() << " |\n";
    for (const auto& spec : plugin->schema().specs()) {
      std::string def = spec.default_value() ? *spec.default_value()
                                             : (spec.required() ? "(required)" : "(not set)");
      if (def.empty()) def = "\"\"";
      std::cout << "| " << spec.name() << " | " << spec.Expected() << " | " << def << " | "
                << spec.unit() << " | " << spec.help() << (spec.repeatable() ? " (repeatable)" : "")
                << " |\n";
    }
    return kOk;
  }
  std::cout << "| plugin | role | version | description |\n| --- | --- | --- | --- |\n";
  int problems = 0;
  for (const auto& listing : loader.List()) {
    if (listing.plugin) {
      std::cout << "| " << listing.name << " | " << fdi::RoleName(listing.plugin->role()) << " | "
                << listing.plugin->version() << " | " << listing.plugin->description() << " |\n";
    } else {
      ++problems;
      std::cerr << "fdi: plugin '" << listing.name << "' cannot be used: " << listing.problem
                << "\n";
    }
  }
  std::cout << "\nsearch path:\n";
  for (const auto& dir : loader.search_path()) {
    std::cout << "  " << dir.dir.string() << " (" << dir.origin << ")\n";
  }
  return problems == 0 ? kOk : kFailed;
}

// Commands of the form `fdi COMMAND CONFIG [options]`.
struct ConfigCommand {
  Parsed parsed;
  std::string config_file;
};

std::optional<ConfigCommand> ParseConfigCommand(const std::vector<std::string>& args,
                                                po::options_description options,
                                                const char* synopsis, const char* text) {
  po::positional_options_description positional;
  positional.add("config", 1);
  options.add_options()("config", po::value<std::string>(), "the chain's INI config");
  Parsed p = Parse(args, options, positional);
  if (p.help) {
    PrintHelp(synopsis, text, options);
    return std::nullopt;
  }
  if (!p.vm.count("config")) throw fdi::ConfigError(std::string("usage: ") + synopsis);
  std::string file = p.vm["config"].as<std::string>();
  return ConfigCommand{std::move(p), std::move(file)};
}

int Check(const std::vector<std::string>& args) {
  const auto cmd = ParseConfigCommand(args, CommonOptions(), "fdi check CONFIG [--set k=v]",
                                      "Loads every plugin, checks every key and wires the chain "
                                      "by channel name; prints the stages in run order. Runs "
                                      "nothing; exits 2 on the first problem.");
  if (!cmd) return kOk;
  const fdi::PluginLoader loader(Strings(cmd->parsed.vm, "plugin-path"));
  const auto chain = fdi::Chain::Build(LoadConfig(cmd->parsed.vm, cmd->config_file), loader);
  std::cout << cmd->config_file << ": the chain is wired.\n\nstages in run order:\n";
  const auto describe = [](const fdi::Stage& s) {
    std::cout << "  [" << s.section() << "] " << s.plugin() << " (" << fdi::RoleName(s.role())
              << ")\n";
    if (!s.inputs().empty()) {
      std::cout << "      reads:";
      for (const auto& in : s.inputs()) std::cout << " " << in.ToString();
      std::cout << "\n";
    }
    std::cout << "      writes:";
    for (const auto& out : s.outputs()) std::cout << " " << out.name;
    std::cout << "\n";
  };
  describe(chain->plant());
  for (const auto* stage : chain->stages()) describe(*stage);
  std::cout << "\ntests:\n";
  for (const auto& t : chain->tests()) {
    std::cout << "  [" << t.section << "] residual " << t.residual << " judged by "
              << (t.threshold.empty() ? t.detector : t.threshold);
    if (!t.gates.empty()) {
      std::cout << ", gated by";
      for (const auto& g : t.gates) std::cout << " " << g;
    }
    std::cout << ", indicates";
    for (const auto& f : t.faults) std::cout << " " << f;
    if (t.faults.empty()) std::cout << " (no fault listed)";
    std::cout << "\n";
  }
  if (chain->tests().empty()) std::cout << "  (none: the chain raises no alarm)\n";
  std::cout << "\nwarm-up: " << chain->warmup_samples() << " samples\n";
  return kOk;
}

int Simulate(const std::vector<std::string>& args) {
  auto options = CommonOptions();
  options.add_options()("output,o", po::value<std::string>()->default_value("plant.csv"),
                        "CSV file to write")("seed", po::value<std::uint64_t>(),
                                             "seed (default: [run] seed)")(
      "force", "replace an existing output file");
  const auto cmd = ParseConfigCommand(args, options, "fdi simulate CONFIG [-o FILE] [--seed N]",
                                      "Runs the [plant] alone and writes t and every plant "
                                      "channel (measured, references, ground truth) to CSV.");
  if (!cmd) return kOk;
  const auto& vm = cmd->parsed.vm;
  const fdi::PluginLoader loader(Strings(vm, "plugin-path"));
  const auto chain = fdi::Chain::Build(LoadConfig(vm, cmd->config_file), loader);
  const std::uint64_t seed =
      vm.count("seed") ? vm["seed"].as<std::uint64_t>() : chain->default_seed();
  const std::string file = vm["output"].as<std::string>();
  const auto n = fdi::SimulateToCsv(chain->plant(), file, vm.count("force") > 0, seed);
  std::cout << "wrote " << n << " samples to " << file << "\n";
  return kOk;
}

int Train(const std::vector<std::string>& args) {
  const auto cmd = ParseConfigCommand(args, CommonOptions(), "fdi train CONFIG [--set k=v]",
                                      "Trains every trainable model of the chain on the "
                                      "fault-free [train] data, saves each to its 'file', then "
                                      "calibrates the stages that need it and prints what they "
                                      "found.");
  if (!cmd) return kOk;
  const fdi::PluginLoader loader(Strings(cmd->parsed.vm, "plugin-path"));
  const auto chain = fdi::Chain::Build(LoadConfig(cmd->parsed.vm, cmd->config_file), loader);
  const auto reports = chain->Train(std::cout);
  if (reports.empty()) std::cout << "no trainable model in the chain.\n";
  chain->Ready();
  const auto calibration = chain->calibration();
  if (!calibration.empty()) std::cout << "calibration:\n" << calibration.dump(2) << "\n";
  return kOk;
}

int Run(const std::vector<std::string>& args) {
  auto options = CommonOptions();
  options.add_options()("output,o", po::value<std::string>(),
                        "run folder (default: runs/<config name>)")(
      "seed", po::value<std::uint64_t>(), "seed (default: [run] seed)")(
      "force", "replace an existing run folder");
  const auto cmd = ParseConfigCommand(args, options, "fdi run CONFIG [-o DIR] [--seed N] [--force]",
                                      "Runs the whole chain and writes the run folder: "
                                      "traces.csv, events.csv, summary.json, config.ini. Prints "
                                      "the detection table.");
  if (!cmd) return kOk;
  const auto& vm = cmd->parsed.vm;
  const fdi::PluginLoader loader(Strings(vm, "plugin-path"));
  const auto chain = fdi::Chain::Build(LoadConfig(vm, cmd->config_file), loader);
  const std::uint64_t seed =
      vm.count("seed") ? vm["seed"].as<std::uint64_t>() : chain->default_seed();
  const fs::path folder = vm.count("output") ? fs::path(vm["output"].as<std::string>())
                                             : fs::path("runs") / fs::path(cmd->config_file).stem();
  const fdi::RunResult result = fdi::RunToFolder(*chain, folder, vm.count("force") > 0, seed);
  fdi::PrintDetectionTable(std::cout, result.metrics);
  std::cout << "\nrun folder: " << folder.string() << "\n";
  return kOk;
}

// Seeds: "1,2,5" or "1-10" or a mix.
std::vector<std::uint64_t> ParseSeeds(const std::string& text) {
  std::vector<std::uint64_t> seeds;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t end = std::min(text.find(',', begin), text.size());
    const std::string item = fdi::parse::Trim(std::string_view(text).substr(begin, end - begin));
    const auto dash = item.find('-');
    const auto a = fdi::parse::Int(item.substr(0, dash));
    const auto b = dash == std::string::npos ? a : fdi::parse::Int(item.substr(dash + 1));
    if (!a || !b || *a < 0 || *b < *a || *b - *a > 1000000) {
      throw fdi::ConfigError("--seeds: '" + item + "' is not a seed or a range such as 1-10.");
    }
    for (auto s = *a; s <= *b; ++s) seeds.push_back(static_cast<std::uint64_t>(s));
    begin = end + 1;
  }
  return seeds;
}

int Bench(const std::vector<std::string>& args) {
  auto options = CommonOptions();
  options.add_options()("seeds", po::value<std::string>()->default_value("1-5"),
                        "seeds to run each chain with: 1-10, or 1,4,9")(
      "variant", po::value<std::vector<std::string>>(),
      "NAME:KEY=VALUE[;KEY=VALUE...]: also run each config with these overrides, as the row "
      "CONFIG/NAME (repeatable)")("configs", po::value<std::vector<std::string>>(),
                                  "chain configs");
  po::positional_options_description positional;
  positional.add("configs", -1);
  const Parsed p = Parse(args, options, positional);
  if (p.help) {
    PrintHelp("fdi bench CONFIG... [--seeds 1-10] [--variant NAME:KEY=VALUE;...]...",
              "Runs each chain once per seed, and once per seed for each variant, and prints one "
              "table of detection rate and median delay per fault type, false alarms per hour "
              "and blind-time share.",
              options);
    return kOk;
  }
  const auto configs = Strings(p.vm, "configs");
  if (configs.empty()) throw fdi::ConfigError("usage: fdi bench CONFIG... [--seeds 1-10]");
  const auto seeds = ParseSeeds(p.vm["seeds"].as<std::string>());
  const fdi::PluginLoader loader(Strings(p.vm, "plugin-path"));
  std::vector<fdi::BenchRow> rows;
  // A variant is a name and overrides applied after --set.
  std::vector<std::pair<std::string, std::vector<std::string>>> variants{{"", {}}};
  for (const auto& text : Strings(p.vm, "variant")) {
    const auto colon = text.find(':');
    std::vector<std::string> overrides;
    if (colon != std::string::npos) {
      for (std::size_t begin = colon + 1; begin <= text.size();) {
        const auto end = std::min(text.find(';', begin), text.size());
        if (end > begin) overrides.push_back(text.substr(begin, end - begin));
        begin = end + 1;
      }
    }
    if (colon == 0 || colon == std::string::npos || overrides.empty()) {
      throw fdi::ConfigError("--variant '" + text +
                             "': expected NAME:SECTION.KEY=VALUE[;SECTION.KEY=VALUE...].");
    }
    variants.emplace_back(text.substr(0, colon), std::move(overrides));
  }
  for (const auto& file : configs) {
    for (const auto& [name, overrides] : variants) {
      fdi::Config config = LoadConfig(p.vm, file);
      for (const auto& assignment : overrides) config.Override(assignment);
      const auto chain = fdi::Chain::Build(config, loader);
      // The chain trains nothing here: models load from their files (train the config first).
      const std::string stem = fs::path(file).stem().string();
      fdi::BenchRow row{name.empty() ? stem : stem + "/" + name, {}};
      for (const auto seed : seeds) row.runs.push_back(chain->Run(seed));
      rows.push_back(std::move(row));
    }
  }
  fdi::PrintBenchTable(std::cout, rows);
  return kOk;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::cout << kUsage;
    return args.empty() ? kBadUsage : kOk;
  }
  if (args[0] == "--version") {
    std::cout << "fdi " << FDI_VERSION << "\n";
    return kOk;
  }
  const std::string command = args[0];
  args.erase(args.begin());
  try {
    if (command == "plugins") return Plugins(args);
    if (command == "check") return Check(args);
    if (command == "simulate") return Simulate(args);
    if (command == "train") return Train(args);
    if (command == "run") return Run(args);
    if (command == "bench") return Bench(args);
    std::cerr << "fdi: unknown command '" << command << "'.\n\n" << kUsage;
    return kBadUsage;
  } catch (const po::error& e) {
    std::cerr << "fdi " << command << ": " << e.what() << " (see fdi " << command << " --help)\n";
    return kBadUsage;
  } catch (const fdi::ConfigError& e) {
    std::cerr << "fdi " << command << ": " << e.what() << "\n";
    return kBadUsage;
  } catch (const std::exception& e) {
    std::cerr << "fdi " << command << ": " << e.what() << "\n";
    return kFailed;
  }
}
