#include "fdi/bench.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <exception>
#include <iomanip>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "fdi/error.hpp"
#include "fdi/io.hpp"
#include "fdi/loader.hpp"

namespace fdi {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void DeclareCampaignParams(ParamSchema& s) {
  s.Add("name", "", "", "The campaign's name (default: the file's name without .ini)");
  s.Add("train", true, "",
        "Train the chains' models before the runs, once per distinct training, into the output "
        "folder's models/ (no: use the model files as they are)");
  s.Add("target", "", "",
        "The fault the curve and the delay plot show (default: the first fault a chain's tests "
        "indicate)");
}
void DeclareGeneratorParams(ParamSchema& s) {
  s.Required("scenario", ParamType::kPath, "",
             "A scenario file whose random parts (profiles, fault ranges) each run draws from "
             "its seed");
  s.Required("runs", ParamType::kInt, "", "Number of generated runs").Min(1).Max(1e7);
  s.Add("base_seed", 1, "", "Run i has seed base_seed + i").Min(0);
}
void DeclareScenariosParams(ParamSchema& s) {
  s.Optional("file", ParamType::kPath, "",
             "A scenario file (the plant's `scenario`), run with every seed; none: each chain's "
             "own plant, with every seed")
      .Repeatable();
  s.Add("seeds", "1", "", "The seeds each file runs with: 1-10, or 1,4,9");
}
void DeclareChainParams(ParamSchema& s) {
  s.Required("config", ParamType::kPath, "", "The chain's config file");
  s.Optional("set", ParamType::kString, "", "An override SECTION.KEY=VALUE applied to this chain")
      .Repeatable();
  s.Optional("sweep", ParamType::kString, "",
             "SECTION.KEY to sweep (a threshold scale): one point of the curve per value");
  s.Optional("values", ParamType::kList, "", "The values of the swept key");
}

template <void (*Declare)(ParamSchema&)>
const ParamSchema& Schema() {
  static const ParamSchema schema = [] {
    ParamSchema s;
    Declare(s);
    return s;
  }();
  return schema;
}

// FNV-1a, 64 bits, as 16 hex digits.
std::string Fnv1a(std::string_view text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

// The text of a config as it decides results: sections, keys, values and the folders relative
// paths are taken from.
std::string ConfigText(const Config& config, const std::vector<std::string>* only_prefixes) {
  std::string text;
  for (const auto& section : config.sections()) {
    if (only_prefixes != nullptr &&
        std::none_of(only_prefixes->begin(), only_prefixes->end(), [&](const std::string& p) {
          return section.name == p || section.name.starts_with(p + ".");
        })) {
      continue;
    }
    text += "[" + section.name + "]\n";
    for (const auto& e : section.entries) {
      text += e.key + " = " + e.value + "    @" + e.base_dir.string() + "\n";
    }
  }
  return text;
}

std::string Number(double value, int precision = 3) {
  if (std::isnan(value)) return "-";
  std::ostringstream text;
  text << std::setprecision(precision) << value;
  return text.str();
}

nlohmann::json NumberOrNull(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(nullptr);
}

std::string Host() {
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0) return "?";
  return name;
}

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

}  // namespace

std::vector<std::uint64_t> ParseSeeds(const std::string& text, const std::string& what) {
  std::vector<std::uint64_t> seeds;
  std::size_t begin = 0;
  while (begin <= text.size()) {
    const std::size_t end = std::min(text.find(',', begin), text.size());
    const std::string item = parse::Trim(std::string_view(text).substr(begin, end - begin));
    const auto dash = item.find('-');
    const auto a = parse::Int(item.substr(0, dash));
    const auto b = dash == std::string::npos ? a : parse::Int(item.substr(dash + 1));
    if (!a || !b || *a < 0 || *b < *a || *b - *a > 1000000) {
      throw ConfigError(what + ": '" + item + "' is not a seed or a range such as 1-10.");
    }
    for (auto s = *a; s <= *b; ++s) seeds.push_back(static_cast<std::uint64_t>(s));
    begin = end + 1;
  }
  return seeds;
}

Campaign Campaign::FromFile(const fs::path& file, const std::vector<std::string>& sets) {
  const Config config = Config::FromFile(file);
  Campaign campaign;
  for (const auto& section : config.sections()) {
    const std::string& n = section.name;
    if (n != "campaign" && n != "generator" && n != "scenarios" && !n.starts_with("chain.")) {
      throw ConfigError(section.origin + ": a campaign has no section [" + n +
                        "]; its sections are [campaign], [generator], [scenarios] and "
                        "[chain.NAME].");
    }
  }
  const Params head = Resolve(config, "campaign", Schema<DeclareCampaignParams>(), "", {});
  campaign.name = head.GetString("name").empty() ? file.stem().string() : head.GetString("name");
  campaign.train = head.GetBool("train");
  campaign.target = head.GetString("target");
  if (config.Find("generator") != nullptr) {
    const Params g = Resolve(config, "generator", Schema<DeclareGeneratorParams>(), "", {});
    const auto base = static_cast<std::uint64_t>(g.GetInt("base_seed"));
    for (std::int64_t i = 0; i < g.GetInt("runs"); ++i) {
      campaign.runs.push_back({g.GetPath("scenario"), base + static_cast<std::uint64_t>(i)});
    }
  }
  if (config.Find("scenarios") != nullptr) {
    const Params s = Resolve(config, "scenarios", Schema<DeclareScenariosParams>(), "", {});
    const auto seeds = ParseSeeds(s.GetString("seeds"), config.Origin("scenarios") + ": seeds");
    if (s.Has("file")) {
      for (const auto& f : s.GetAll("file")) {
        for (const auto seed : seeds) campaign.runs.push_back({fs::path(f), seed});
      }
    } else {
      for (const auto seed : seeds) campaign.runs.push_back({fs::path(), seed});
    }
  }
  if (campaign.runs.empty()) {
    throw ConfigError(file.string() +
                      ": the campaign has no runs; give a [generator] (scenario, runs) or "
                      "[scenarios] (seeds, and scenario files).");
  }
  for (const auto& section : config.SectionsWithPrefix("chain")) {
    const Params c = Resolve(config, section, Schema<DeclareChainParams>(), "", {});
    const std::string family = section.substr(6);
    Config base;
    try {
      base = Config::FromFile(c.GetPath("config"));
    } catch (const ConfigError& e) {
      throw ConfigError(config.Origin(section) + ": [" + section + "] config = '" +
                        c.GetPath("config").string() + "': " + e.what());
    }
    for (const auto& assignment : sets) base.Override(assignment);
    if (c.Has("set")) {
      for (const auto& assignment : c.GetAll("set")) base.Override(assignment);
    }
    if (c.Has("sweep") != c.Has("values")) {
      throw ConfigError(config.Origin(section) + ": [" + section +
                        "] needs both 'sweep = SECTION.KEY' and 'values = V1 V2 ...', or neither.");
    }
    if (!c.Has("sweep")) {
      campaign.chains.push_back({family, family, "", "", std::move(base)});
      continue;
    }
    const std::string key = c.GetString("sweep");
    const auto values = c.GetList("values");
    if (values.empty()) {
      throw ConfigError(config.Origin(section) + ": [" + section + "] values is empty.");
    }
    for (const auto& v : values) {
      Config point = base;
      point.Override(key + "=" + v);
      campaign.chains.push_back({family + "@" + v, family, key, v, std::move(point)});
    }
  }
  if (campaign.chains.empty()) {
    throw ConfigError(file.string() +
                      ": the campaign has no [chain.NAME] section (config = FILE).");
  }
  for (std::size_t i = 0; i < campaign.chains.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (campaign.chains[i].name == campaign.chains[j].name) {
        throw ConfigError(file.string() + ": two chains are named " + campaign.chains[i].name +
                          " (a value listed twice in 'values'?).");
      }
    }
  }
  return campaign;
}

Campaign Campaign::FromConfigs(const std::vector<std::string>& files,
                               const std::vector<std::string>& variants,
                               const std::vector<std::uint64_t>& seeds,
                               const std::vector<std::string>& sets) {
  Campaign campaign;
  campaign.name = "bench";
  campaign.train = false;
  // A variant is a name and overrides applied after --set.
  std::vector<std::pair<std::string, std::vector<std::string>>> parsed{{"", {}}};
  for (const auto& text : variants) {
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
      throw ConfigError("--variant '" + text +
                        "': expected NAME:SECTION.KEY=VALUE[;SECTION.KEY=VALUE...].");
    }
    parsed.emplace_back(text.substr(0, colon), std::move(overrides));
  }
  for (const auto& file : files) {
    const std::string stem = fs::path(file).stem().string();
    for (const auto& [name, overrides] : parsed) {
      Config config = Config::FromFile(file);
      for (const auto& assignment : sets) config.Override(assignment);
      for (const auto& assignment : overrides) config.Override(assignment);
      const std::string chain = name.empty() ? stem : stem + "/" + name;
      campaign.chains.push_back({chain, chain, "", "", std::move(config)});
    }
  }
  for (const auto seed : seeds) campaign.runs.push_back({fs::path(), seed});
  return campaign;
}

std::string Campaign::Digest() const {
  std::string text = "train " + std::to_string(train) + "\n";
  for (const auto& c : chains) text += "chain " + c.name + "\n" + ConfigText(c.config, nullptr);
  for (const auto& r : runs)
    text += "run " + r.scenario.string() + " " + std::to_string(r.seed) + "\n";
  return Fnv1a(text);
}

// ---- Results as JSON ---------------------------------------------------------------------------

nlohmann::json BenchResults::ToJson() const {
  nlohmann::json out = nlohmann::json::object();
  out["campaign"] = campaign;
  out["digest"] = digest;
  out["shard"] = {{"index", shard_index + 1}, {"count", shard_count}};
  out["target"] = target;
  nlohmann::json chain_array = nlohmann::json::array();
  for (const auto& c : chains) {
    chain_array.push_back({{"name", c.name},
                           {"family", c.family},
                           {"sweep_key", c.sweep_key},
                           {"sweep_value", c.sweep_value},
                           {"faults", c.faults},
                           {"plugins", c.plugins},
                           {"config", c.config}});
  }
  out["chains"] = std::move(chain_array);
  nlohmann::json run_array = nlohmann::json::array();
  for (const auto& r : runs)
    run_array.push_back({{"scenario", r.scenario.string()}, {"seed", r.seed}});
  out["runs"] = std::move(run_array);
  nlohmann::json job_array = nlohmann::json::array();
  const auto r = static_cast<std::int64_t>(runs.size());
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const RunResult& result = results[i];
    job_array.push_back({{"job", jobs[i]},
                         {"chain", chains[static_cast<std::size_t>(jobs[i] / r)].name},
                         {"run", jobs[i] % r},
                         {"seed", result.seed},
                         {"compute_seconds", result.compute_seconds},
                         {"metrics", result.metrics.ToJson()}});
  }
  out["jobs"] = std::move(job_array);
  out["provenance"] = provenance;
  return out;
}

BenchResults BenchResults::FromJson(const nlohmann::json& json, const std::string& origin) {
  BenchResults b;
  try {
    b.campaign = json.at("campaign").get<std::string>();
    b.digest = json.at("digest").get<std::string>();
    b.shard_index = json.at("shard").at("index").get<int>() - 1;
    b.shard_count = json.at("shard").at("count").get<int>();
    b.target = json.at("target").get<std::string>();
    for (const auto& c : json.at("chains")) {
      b.chains.push_back({c.at("name").get<std::string>(), c.at("family").get<std::string>(),
                          c.at("sweep_key").get<std::string>(),
                          c.at("sweep_value").get<std::string>(),
                          c.at("faults").get<std::vector<std::string>>(), c.at("plugins"),
                          c.at("config").get<std::string>()});
    }
    for (const auto& r : json.at("runs")) {
      b.runs.push_back(
          {fs::path(r.at("scenario").get<std::string>()), r.at("seed").get<std::uint64_t>()});
    }
    const auto total = static_cast<std::int64_t>(b.chains.size() * b.runs.size());
    for (const auto& j : json.at("jobs")) {
      const auto job = j.at("job").get<std::int64_t>();
      if (job < 0 || job >= total || (!b.jobs.empty() && job <= b.jobs.back())) {
        throw DataError("job " + std::to_string(job) + " is out of order or range");
      }
      b.jobs.push_back(job);
      RunResult result;
      result.seed = j.at("seed").get<std::uint64_t>();
      result.compute_seconds = j.at("compute_seconds").get<double>();
      result.metrics = MetricsSummary::FromJson(j.at("metrics"));
      b.results.push_back(std::move(result));
    }
    b.provenance = json.value("provenance", nlohmann::json::object());
  } catch (const nlohmann::json::exception& e) {
    throw DataError(origin + ": not the results of fdi bench (" + e.what() + ").");
  } catch (const DataError& e) {
    throw DataError(origin + ": " + e.what() + ".");
  }
  return b;
}

// ---- Running ---------------------------------------------------------------------------------

namespace {

// The training that decides a chain's models: its model, data and train sections.
std::string TrainingKey(const Config& config) {
  static const std::vector<std::string> prefixes{"model", "data", "train"};
  return ConfigText(config, &prefixes);
}

void DrawProgress(std::int64_t done, std::int64_t total, double seconds) {
  constexpr int kWidth = 30;
  const int filled = total > 0 ? static_cast<int>(kWidth * done / total) : kWidth;
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kWidth, ' ');
  std::fprintf(stderr, "\r[%s] %lld/%lld runs, %.0f s", bar.c_str(), static_cast<long long>(done),
               static_cast<long long>(total), seconds);
  std::fflush(stderr);
}

}  // namespace

BenchResults RunCampaign(const Campaign& campaign, const PluginLoader& loader,
                         const BenchOptions& options, std::ostream& log) {
  FDI_DEMAND(options.shard_count >= 1 && options.shard_index >= 0 &&
                 options.shard_index < options.shard_count,
             "the shard lies within its count");
  const auto start = std::chrono::steady_clock::now();
  BenchResults out;
  out.campaign = campaign.name;
  out.digest = campaign.Digest();
  out.shard_index = options.shard_index;
  out.shard_count = options.shard_count;
  out.runs = campaign.runs;

  // The scenario of each run, as an index into the distinct scenarios.
  std::vector<fs::path> scenarios;
  std::vector<std::size_t> scenario_of;
  for (const auto& r : campaign.runs) {
    auto it = std::find(scenarios.begin(), scenarios.end(), r.scenario);
    if (it == scenarios.end()) it = scenarios.insert(scenarios.end(), r.scenario);
    scenario_of.push_back(static_cast<std::size_t>(it - scenarios.begin()));
  }
  std::vector<Config> configs;
  for (const auto& c : campaign.chains) configs.push_back(c.config);

  // Training, once per distinct training, into the models folder.
  nlohmann::json trained = nlohmann::json::array();
  if (campaign.train) {
    std::vector<std::string> keys;
    for (std::size_t c = 0; c < configs.size(); ++c) {
      const std::string key = TrainingKey(configs[c]);
      auto it = std::find(keys.begin(), keys.end(), key);
      const bool first = it == keys.end();
      if (first) it = keys.insert(keys.end(), key);
      const auto index = static_cast<std::size_t>(it - keys.begin());
      const fs::path folder = options.models_folder / ("training-" + std::to_string(index + 1));
      for (const auto& model : configs[c].SectionsWithPrefix("model")) {
        configs[c].Override(model + ".file=" + (folder / (model + ".json")).string());
      }
      if (!first) continue;
      fs::create_directories(folder);
      const auto chain = Chain::Build(configs[c], loader);
      log << "training " << campaign.chains[c].name << " (training " << index + 1 << ")\n";
      for (const auto& report : chain->Train(log)) {
        const fs::path shown =
            options.models_label.empty()
                ? report.file
                : options.models_label / report.file.lexically_relative(options.models_folder);
        trained.push_back({{"training", index + 1},
                           {"first_chain", campaign.chains[c].name},
                           {"model", report.section},
                           {"file", shown.string()},
                           {"training_rows", report.training_rows},
                           {"validation_rows", report.validation_rows}});
      }
    }
  }
  const auto with_scenario = [&](std::size_t c, std::size_t s) {
    Config config = configs[c];
    if (!scenarios[s].empty()) config.Override("plant.scenario=" + scenarios[s].string());
    return config;
  };

  // What each chain is, from one build (on the first scenario).
  for (std::size_t c = 0; c < configs.size(); ++c) {
    const BenchChain& bc = campaign.chains[c];
    std::unique_ptr<Chain> chain;
    try {
      chain = Chain::Build(with_scenario(c, 0), loader);
    } catch (const ConfigError& e) {
      throw ConfigError("chain " + bc.name + ": " + e.what());
    }
    std::string config = ToIni(chain->resolved());
    if (!options.models_label.empty() && !options.models_folder.empty()) {
      const std::string from = options.models_folder.string(), to = options.models_label.string();
      for (auto at = config.find(from); at != std::string::npos; at = config.find(from, at)) {
        config.replace(at, from.size(), to);
        at += to.size();
      }
    }
    BenchChainInfo info{bc.name, bc.family,        bc.sweep_key,     bc.sweep_value,
                        {},      chain->plugins(), std::move(config)};
    for (const auto& t : chain->tests()) {
      for (const auto& f : t.faults) {
        if (std::find(info.faults.begin(), info.faults.end(), f) == info.faults.end()) {
          info.faults.push_back(f);
        }
      }
    }
    out.chains.push_back(std::move(info));
  }
  out.target = campaign.target;
  if (out.target.empty()) {
    for (const auto& info : out.chains) {
      if (!info.faults.empty()) {
        out.target = info.faults.front();
        break;
      }
    }
  }

  for (std::int64_t j = options.shard_index; j < campaign.jobs(); j += options.shard_count) {
    out.jobs.push_back(j);
  }
  out.results.resize(out.jobs.size());
  const auto total = static_cast<std::int64_t>(out.jobs.size());
  int threads = options.threads > 0
                    ? options.threads
                    : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  threads = static_cast<int>(std::max<std::int64_t>(1, std::min<std::int64_t>(threads, total)));

  const std::size_t instances = configs.size() * scenarios.size();
  const auto runs = static_cast<std::int64_t>(campaign.runs.size());
  std::atomic<std::int64_t> next{0}, done{0};
  std::atomic<bool> stop{false};
  std::mutex build_mutex, error_mutex;
  std::exception_ptr error;
  std::string error_where;
  const auto work = [&] {
    std::vector<std::unique_ptr<Chain>> chains(instances);
    while (!stop.load()) {
      const std::int64_t i = next.fetch_add(1);
      if (i >= total) break;
      const std::int64_t job = out.jobs[static_cast<std::size_t>(i)];
      const auto c = static_cast<std::size_t>(job / runs);
      const auto r = static_cast<std::size_t>(job % runs);
      const std::size_t s = scenario_of[r];
      try {
        auto& chain = chains[c * scenarios.size() + s];
        if (!chain) {
          const Config config = with_scenario(c, s);
          const std::lock_guard<std::mutex> lock(build_mutex);
          chain = Chain::Build(config, loader);
        }
        out.results[static_cast<std::size_t>(i)] = chain->Run(campaign.runs[r].seed);
      } catch (...) {
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) {
          error = std::current_exception();
          error_where = "chain " + campaign.chains[c].name + ", run " + std::to_string(r + 1) +
                        " (" +
                        (campaign.runs[r].scenario.empty() ? std::string("its own scenario")
                                                           : campaign.runs[r].scenario.string()) +
                        ", seed " + std::to_string(campaign.runs[r].seed) + ")";
        }
        stop = true;
      }
      done.fetch_add(1);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  std::thread progress;
  if (options.progress) {
    progress = std::thread([&] {
      while (done.load() < total && !stop.load()) {
        DrawProgress(
            done.load(), total,
            std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
      }
    });
  }
  work();
  for (auto& t : pool) t.join();
  if (progress.joinable()) progress.join();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (options.progress) {
    DrawProgress(done.load(), total, seconds);
    std::fprintf(stderr, "\n");
  }
  if (error) {
    try {
      std::rethrow_exception(error);
    } catch (const ConfigError& e) {
      throw ConfigError(error_where + ": " + e.what());
    } catch (const std::exception& e) {
      throw RunError(error_where + ": " + e.what());
    }
  }
  out.provenance = {{"host", Host()},
                    {"date", UtcNow()},
                    {"fdi_version", FDI_VERSION},
                    {"threads", threads},
                    {"cores", std::thread::hardware_concurrency()},
                    {"wall_seconds", seconds},
                    {"trained", trained}};
  return out;
}

BenchResults MergeShards(std::vector<BenchResults> shards,
                         const std::vector<std::string>& origins) {
  FDI_DEMAND(!shards.empty() && shards.size() == origins.size(), "one origin per shard");
  BenchResults merged = shards.front();
  merged.shard_index = 0;
  merged.shard_count = 1;
  merged.jobs.clear();
  merged.results.clear();
  std::vector<std::pair<std::int64_t, RunResult>> all;
  nlohmann::json provenance = nlohmann::json::array();
  for (std::size_t i = 0; i < shards.size(); ++i) {
    BenchResults& s = shards[i];
    if (s.digest != merged.digest) {
      throw DataError(origins[i] + ": its campaign (digest " + s.digest + ") is not the one of " +
                      origins.front() + " (digest " + merged.digest + ").");
    }
    if (s.shard_count != shards.front().shard_count) {
      throw DataError(origins[i] + ": shard " + std::to_string(s.shard_index + 1) + "/" +
                      std::to_string(s.shard_count) + " does not match " + origins.front() +
                      " (of " + std::to_string(shards.front().shard_count) + ").");
    }
    for (std::size_t k = 0; k < s.jobs.size(); ++k)
      all.emplace_back(s.jobs[k], std::move(s.results[k]));
    provenance.push_back(s.provenance);
  }
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  const auto total = static_cast<std::int64_t>(merged.chains.size() * merged.runs.size());
  for (std::int64_t j = 0; j < total; ++j) {
    const auto k = static_cast<std::size_t>(j);
    if (k >= all.size() || all[k].first != j) {
      const bool twice = k < all.size() && all[k].first < j;
      throw DataError("the shards " + std::string(twice ? "repeat" : "miss") + " job " +
                      std::to_string(twice ? all[k].first : j) + " of " + std::to_string(total) +
                      "; merge every shard of the campaign, each once.");
    }
  }
  if (all.size() != static_cast<std::size_t>(total)) {
    throw DataError("the shards repeat a job; merge every shard of the campaign, each once.");
  }
  for (auto& [job, result] : all) {
    merged.jobs.push_back(job);
    merged.results.push_back(std::move(result));
  }
  merged.provenance = {{"shards", provenance}};
  return merged;
}

// ---- Figures and report ------------------------------------------------------------------------

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const double position = q * static_cast<double>(values.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, values.size() - 1);
  const double w = position - static_cast<double>(below);
  return values[below] + w * (values[above] - values[below]);
}

std::vector<BenchFigures> ComputeFigures(const BenchResults& results) {
  FDI_DEMAND(results.jobs.size() == results.chains.size() * results.runs.size(),
             "figures need every job (merge the shards first)");
  const std::size_t runs = results.runs.size();
  std::vector<std::string> faults;
  for (const auto& r : results.results) {
    for (const auto& e : r.metrics.episodes) {
      if (std::find(faults.begin(), faults.end(), e.fault) == faults.end())
        faults.push_back(e.fault);
    }
  }
  std::vector<BenchFigures> figures;
  for (std::size_t c = 0; c < results.chains.size(); ++c) {
    BenchFigures chain;
    chain.chain = results.chains[c].name;
    chain.runs = static_cast<std::int64_t>(runs);
    double fault_free = 0.0, blind = 0.0, duration = 0.0, compute = 0.0;
    std::int64_t samples = 0;
    for (std::size_t r = 0; r < runs; ++r) {
      const RunResult& run = results.results[c * runs + r];
      chain.false_alarms += run.metrics.false_alarms;
      fault_free += run.metrics.fault_free_s;
      blind += run.metrics.blind_time_s;
      duration += run.metrics.duration_s;
      samples += run.metrics.samples;
      compute += run.compute_seconds;
    }
    chain.fault_free_h = fault_free / 3600.0;
    chain.false_alarms_per_hour =
        fault_free > 0.0 ? static_cast<double>(chain.false_alarms) / chain.fault_free_h : kNaN;
    chain.blind_share = duration > 0.0 ? blind / duration : kNaN;
    chain.us_per_sample = samples > 0 ? 1e6 * compute / static_cast<double>(samples) : kNaN;
    bool any = false;
    for (const auto& fault : faults) {
      BenchFigures f = chain;
      f.fault = fault;
      std::vector<double> delays;
      std::int64_t isolated = 0;
      for (std::size_t r = 0; r < runs; ++r) {
        for (const auto& e : results.results[c * runs + r].metrics.episodes) {
          if (e.fault != fault) continue;
          ++f.episodes;
          if (!e.detected) continue;
          ++f.detected;
          delays.push_back(e.delay_s);
          if (e.isolated_as == fault) ++isolated;
        }
      }
      if (f.episodes == 0) continue;
      any = true;
      f.detection_rate = static_cast<double>(f.detected) / static_cast<double>(f.episodes);
      f.median_delay_s = Quantile(delays, 0.5);
      f.p90_delay_s = Quantile(delays, 0.9);
      f.isolation_accuracy =
          f.detected > 0 ? static_cast<double>(isolated) / static_cast<double>(f.detected) : kNaN;
      figures.push_back(std::move(f));
    }
    if (!any) {
      chain.detection_rate = chain.median_delay_s = chain.p90_delay_s = kNaN;
      chain.isolation_accuracy = kNaN;
      figures.push_back(std::move(chain));
    }
  }
  return figures;
}

void PrintBenchTable(std::ostream& out, const std::vector<BenchFigures>& figures) {
  out << "| chain | fault | runs | episodes | detected | detection rate | median delay [s] | "
         "p90 delay [s] | isolated right | false alarms | false alarms / h | blind share | "
         "us / sample |\n"
      << "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: "
         "|\n";
  for (const auto& f : figures) {
    out << "| " << f.chain << " | " << (f.fault.empty() ? "-" : f.fault) << " | " << f.runs << " | "
        << f.episodes << " | " << f.detected << " | " << Number(f.detection_rate) << " | "
        << Number(f.median_delay_s, 6) << " | " << Number(f.p90_delay_s, 6) << " | "
        << Number(f.isolation_accuracy) << " | " << f.false_alarms << " | "
        << Number(f.false_alarms_per_hour) << " | " << Number(f.blind_share) << " | "
        << Number(f.us_per_sample) << " |\n";
  }
}

namespace {

std::string CsvField(const std::string& text) {
  if (text.find_first_of(",\"\n") == std::string::npos) return text;
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"') quoted += '"';
    quoted += c;
  }
  return quoted + "\"";
}

std::string Full(double value) {
  if (std::isnan(value)) return "";
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", value);
  return text;
}

std::string ShellQuote(const std::string& text) {
  std::string quoted = "'";
  for (const char c : text) {
    if (c == '\'') {
      quoted += "'\\''";
    } else {
      quoted += c;
    }
  }
  return quoted + "'";
}

std::string GnuplotString(const std::string& text) {
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') quoted += '\\';
    quoted += c;
  }
  return quoted + "\"";
}

}  // namespace

namespace {
// Twelve colours that stay apart (gnuplot's default set repeats after eight).
constexpr int kStyles = 12;
const std::string kLineColours =
    "set style line 1 lc rgb \"#1f77b4\"\nset style line 2 lc rgb \"#d62728\"\n"
    "set style line 3 lc rgb \"#2ca02c\"\nset style line 4 lc rgb \"#ff7f0e\"\n"
    "set style line 5 lc rgb \"#9467bd\"\nset style line 6 lc rgb \"#8c564b\"\n"
    "set style line 7 lc rgb \"#e377c2\"\nset style line 8 lc rgb \"#7f7f7f\"\n"
    "set style line 9 lc rgb \"#bcbd22\"\nset style line 10 lc rgb \"#17becf\"\n"
    "set style line 11 lc rgb \"#000000\"\nset style line 12 lc rgb \"#aec7e8\"\n";
// Where a chain without false alarms sits on the curve's log axis.
constexpr double kNoFalseAlarm = 0.01;
}  // namespace

std::string WriteBenchReport(const BenchResults& results, const fs::path& folder) {
  const auto figures = ComputeFigures(results);
  std::ostringstream md;
  md << "# fdi bench: " << results.campaign << "\n\n" << results.runs.size() << " runs per chain";
  if (!results.target.empty()) md << "; curve and delays for `" << results.target << "`";
  md << ".\n\n";
  PrintBenchTable(md, figures);
  WriteFileAtomically(folder / "bench.md", md.str());

  std::string csv =
      "chain,fault,runs,episodes,detected,detection_rate,median_delay_s,p90_delay_s,"
      "isolation_accuracy,false_alarms,fault_free_h,false_alarms_per_hour,blind_share,"
      "us_per_sample\n";
  for (const auto& f : figures) {
    csv += CsvField(f.chain) + "," + CsvField(f.fault) + "," + std::to_string(f.runs) + "," +
           std::to_string(f.episodes) + "," + std::to_string(f.detected) + "," +
           Full(f.detection_rate) + "," + Full(f.median_delay_s) + "," + Full(f.p90_delay_s) + "," +
           Full(f.isolation_accuracy) + "," + std::to_string(f.false_alarms) + "," +
           Full(f.fault_free_h) + "," + Full(f.false_alarms_per_hour) + "," + Full(f.blind_share) +
           "," + Full(f.us_per_sample) + "\n";
  }
  WriteFileAtomically(folder / "bench.csv", csv);

  nlohmann::json json = results.ToJson();
  nlohmann::json figure_array = nlohmann::json::array();
  for (const auto& f : figures) {
    figure_array.push_back({{"chain", f.chain},
                            {"fault", f.fault},
                            {"runs", f.runs},
                            {"episodes", f.episodes},
                            {"detected", f.detected},
                            {"detection_rate", NumberOrNull(f.detection_rate)},
                            {"median_delay_s", NumberOrNull(f.median_delay_s)},
                            {"p90_delay_s", NumberOrNull(f.p90_delay_s)},
                            {"isolation_accuracy", NumberOrNull(f.isolation_accuracy)},
                            {"false_alarms", f.false_alarms},
                            {"fault_free_h", f.fault_free_h},
                            {"false_alarms_per_hour", NumberOrNull(f.false_alarms_per_hour)},
                            {"blind_share", NumberOrNull(f.blind_share)},
                            {"us_per_sample", NumberOrNull(f.us_per_sample)}});
  }
  json["figures"] = std::move(figure_array);
  WriteFileAtomically(folder / "bench.json", json.dump(1) + "\n");

  // The curve: per family, detection rate of the target fault against false alarms per hour,
  // one point per swept value (one point for a chain that is not swept).
  std::map<std::string, const BenchFigures*> target_of, any_of;
  for (const auto& f : figures) {
    any_of.emplace(f.chain, &f);
    if (f.fault == results.target) target_of[f.chain] = &f;
  }
  std::vector<std::string> families;
  for (const auto& c : results.chains) {
    if (std::find(families.begin(), families.end(), c.family) == families.end()) {
      families.push_back(c.family);
    }
  }
  std::string curve = "family,sweep_key,sweep_value,chain,false_alarms_per_hour,detection_rate\n";
  std::string curve_gp =
      "# fdi bench: detection rate of " + results.target +
      " against false alarms per hour, per chain (written by fdi bench; `gnuplot curve.gp`).\n"
      "set terminal pngcairo size 1000,650 font \",11\" noenhanced\nset output \"curve.png\"\n"
      "set title " +
      GnuplotString("Campaign " + results.campaign + ": " + results.target) +
      "\nset xlabel \"false alarms per hour of fault-free time (log; none drawn at " +
      Full(kNoFalseAlarm) +
      ")\"\nset logscale x\nset ylabel \"detection rate\"\nset yrange [-0.02:1.05]\n"
      "set key outside right\nset grid\n" +
      kLineColours;
  std::string plots;
  for (std::size_t k = 0; k < families.size(); ++k) {
    std::string block = "$f" + std::to_string(k) + " << EOD\n";
    int points = 0;
    for (const auto& c : results.chains) {
      if (c.family != families[k]) continue;
      const auto it = target_of.find(c.name);
      const double fa = any_of.at(c.name)->false_alarms_per_hour;
      const double rate = it != target_of.end() ? it->second->detection_rate : kNaN;
      curve += CsvField(c.family) + "," + CsvField(c.sweep_key) + "," + CsvField(c.sweep_value) +
               "," + CsvField(c.name) + "," + Full(fa) + "," + Full(rate) + "\n";
      if (std::isfinite(fa) && std::isfinite(rate)) {
        block += Full(std::max(fa, kNoFalseAlarm)) + " " + Full(rate) + "\n";
        ++points;
      }
    }
    curve_gp += block + "EOD\n";
    // A swept chain is a line; a single chain a larger mark. Colour and mark differ per chain.
    const std::string style = std::string(points > 1 ? " with linespoints" : " with points") +
                              " ls " + std::to_string(k % kStyles + 1) + " pt " +
                              std::to_string(k % 13 + 1) + (points > 1 ? "" : " ps 2");
    plots += std::string(plots.empty() ? "plot " : ", \\\n     ") + "$f" + std::to_string(k) +
             " using 1:2" + style + " title " + GnuplotString(families[k]);
  }
  curve_gp += plots + "\n";
  WriteFileAtomically(folder / "curve.csv", curve);
  WriteFileAtomically(folder / "curve.gp", curve_gp);

  // Delays of the target fault: the empirical distribution per chain; of a swept chain, the
  // point whose false-alarm rate is nearest (in ratio) to that of the campaign's first chain,
  // so the chains are compared at one false-alarm budget.
  std::vector<bool> shown(results.chains.size(), false);
  {
    const double reference = any_of.at(results.chains.front().name)->false_alarms_per_hour;
    const auto distance = [&](std::size_t c) {
      const double fa = any_of.at(results.chains[c].name)->false_alarms_per_hour;
      if (!std::isfinite(fa) || !std::isfinite(reference)) return 0.0;
      return std::abs(std::log((fa + kNoFalseAlarm) / (reference + kNoFalseAlarm)));
    };
    std::map<std::string, std::size_t> nearest;
    for (std::size_t c = 0; c < results.chains.size(); ++c) {
      if (results.chains[c].sweep_key.empty()) {
        shown[c] = true;
        continue;
      }
      const auto [it, fresh] = nearest.emplace(results.chains[c].family, c);
      if (!fresh && distance(c) < distance(it->second)) it->second = c;
    }
    for (const auto& [family, c] : nearest) shown[c] = true;
  }
  std::string delays = "chain,delay_s,fraction_detected_by\n";
  std::string delays_gp =
      "# fdi bench: distribution of the detection delay of " + results.target +
      " per chain (written by fdi bench; `gnuplot delays.gp`).\n"
      "set terminal pngcairo size 1000,650 font \",11\" noenhanced\nset output \"delays.png\"\n"
      "set title " +
      GnuplotString("Campaign " + results.campaign + ": delay of " + results.target) +
      "\nset xlabel \"detection delay [s]\"\nset ylabel \"share of episodes detected by then\"\n"
      "set yrange [0:1.02]\nset key outside right\nset grid\n" +
      kLineColours + "set label 1 " +
      GnuplotString("swept chains at the false-alarm rate nearest " +
                    Number(any_of.at(results.chains.front().name)->false_alarms_per_hour) +
                    " / h (" + results.chains.front().name + ")") +
      " at graph 0.02, graph 0.96\n";
  plots.clear();
  int drawn = 0;
  const std::size_t runs = results.runs.size();
  for (std::size_t c = 0; c < results.chains.size(); ++c) {
    if (!shown[c]) continue;
    std::vector<double> d;
    std::int64_t episodes = 0;
    for (std::size_t r = 0; r < runs; ++r) {
      for (const auto& e : results.results[c * runs + r].metrics.episodes) {
        if (e.fault != results.target) continue;
        ++episodes;
        if (e.detected) d.push_back(e.delay_s);
      }
    }
    std::sort(d.begin(), d.end());
    std::string block = "$d" + std::to_string(c) + " << EOD\n0 0\n";
    for (std::size_t i = 0; i < d.size(); ++i) {
      const double fraction = static_cast<double>(i + 1) / static_cast<double>(episodes);
      delays += CsvField(results.chains[c].name) + "," + Full(d[i]) + "," + Full(fraction) + "\n";
      block += Full(d[i]) + " " + Full(fraction) + "\n";
    }
    if (d.empty()) continue;
    delays_gp += block + "EOD\n";
    plots +=
        std::string(plots.empty() ? "plot " : ", \\\n     ") + "$d" + std::to_string(c) +
        " using 1:2 with steps ls " + std::to_string(drawn++ % kStyles + 1) + " lw 2 title " +
        GnuplotString(results.chains[c].name + " (" +
                      Number(any_of.at(results.chains[c].name)->false_alarms_per_hour) + " / h)");
  }
  delays_gp += plots.empty()
                   ? "set label 2 \"no detection\" at graph 0.4, graph 0.5\nplot NaN notitle\n"
                   : plots + "\n";
  WriteFileAtomically(folder / "delays.csv", delays);
  WriteFileAtomically(folder / "delays.gp", delays_gp);

  if (std::system("command -v gnuplot >/dev/null 2>&1") != 0) {
    return "gnuplot is not installed: curve.png and delays.png were not drawn (the scripts "
           "curve.gp and delays.gp are in the folder).";
  }
  const std::string command =
      "cd " + ShellQuote(folder.string()) +
      " && gnuplot curve.gp 2>gnuplot.log && gnuplot delays.gp 2>>gnuplot.log";
  if (std::system(command.c_str()) != 0) {
    return "gnuplot failed on curve.gp or delays.gp (see gnuplot.log).";
  }
  std::error_code ec;
  if (fs::file_size(folder / "gnuplot.log", ec) == 0) fs::remove(folder / "gnuplot.log", ec);
  return "";
}

}  // namespace fdi
