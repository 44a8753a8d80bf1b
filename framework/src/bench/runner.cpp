// Running a campaign: its models trained once per distinct training, what each chain is, and
// the jobs of a shard over threads, each thread with chains of its own.

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>

#include "bench_text.hpp"
#include "fdi/bench.hpp"
#include "fdi/error.hpp"
#include "fdi/loader.hpp"

namespace fdi {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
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

void DrawProgress(std::int64_t done, std::int64_t total, double seconds) {
  constexpr int kWidth = 30;
  const int filled = total > 0 ? static_cast<int>(kWidth * done / total) : kWidth;
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kWidth, ' ');
  std::fprintf(stderr, "\r[%s] %lld/%lld runs, %.0f s", bar.c_str(), static_cast<long long>(done),
               static_cast<long long>(total), seconds);
  std::fflush(stderr);
}

// The training that decides a chain's models: its model, data and train sections.
std::string TrainingKey(const Config& config) {
  static const std::vector<std::string> prefixes{"model", "data", "train"};
  return bench_text::ConfigText(config, &prefixes);
}

// The distinct scenarios of the runs, and the scenario of each run as an index into them.
struct Scenarios {
  std::vector<fs::path> files;
  std::vector<std::size_t> of_run;
};

Scenarios DistinctScenarios(const std::vector<BenchRun>& runs) {
  Scenarios s;
  for (const auto& r : runs) {
    auto it = std::find(s.files.begin(), s.files.end(), r.scenario);
    if (it == s.files.end()) it = s.files.insert(s.files.end(), r.scenario);
    s.of_run.push_back(static_cast<std::size_t>(it - s.files.begin()));
  }
  return s;
}

// The config on `scenario` ("": on the config's own).
Config WithScenario(Config config, const fs::path& scenario) {
  if (!scenario.empty()) config.Override("plant.scenario=" + scenario.string());
  return config;
}

// Trains the chains' models, once per distinct training, into the models folder's training-K/,
// and points every chain's model files there. Returns what was trained, for the provenance.
nlohmann::json TrainModels(const Campaign& campaign, const PluginLoader& loader,
                           const BenchOptions& options, std::vector<Config>& configs,
                           std::ostream& log) {
  nlohmann::json trained = nlohmann::json::array();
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
  return trained;
}

// `config` with the models folder named as its label.
std::string LabelModels(std::string config, const BenchOptions& options) {
  if (options.models_label.empty() || options.models_folder.empty()) return config;
  const std::string from = options.models_folder.string(), to = options.models_label.string();
  for (auto at = config.find(from); at != std::string::npos; at = config.find(from, at)) {
    config.replace(at, from.size(), to);
    at += to.size();
  }
  return config;
}

// What a chain is, from one build of `config`.
BenchChainInfo DescribeChain(const BenchChain& bc, const Config& config, const PluginLoader& loader,
                             const BenchOptions& options, bool trained,
                             std::vector<InputFile>& inputs) {
  std::unique_ptr<Chain> chain;
  try {
    chain = Chain::Build(config, loader);
  } catch (const ConfigError& e) {
    throw ConfigError("chain " + bc.name + ": " + e.what());
  }
  BenchChainInfo info{bc.name,
                      bc.family,
                      bc.sweep_key,
                      bc.sweep_value,
                      {},
                      chain->plugins(),
                      LabelModels(ToIni(chain->resolved()), options)};
  // Models the bench trains are outputs, not inputs.
  for (auto& input : chain->input_files(!trained)) {
    input.origin = "chain " + bc.name + " " + input.origin;
    inputs.push_back(std::move(input));
  }
  for (const auto& t : chain->tests()) {
    for (const auto& f : t.faults) {
      if (std::find(info.faults.begin(), info.faults.end(), f) == info.faults.end()) {
        info.faults.push_back(f);
      }
    }
  }
  return info;
}

// The first fault a chain's tests indicate, or "".
std::string FirstFault(const std::vector<BenchChainInfo>& chains) {
  for (const auto& info : chains) {
    if (!info.faults.empty()) return info.faults.front();
  }
  return "";
}

int ThreadCount(int requested, std::int64_t jobs) {
  const int threads = requested > 0
                          ? requested
                          : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  return static_cast<int>(std::max<std::int64_t>(1, std::min<std::int64_t>(threads, jobs)));
}

// The jobs of a shard over threads. Each thread builds its own chains, one per chain and
// scenario, as its jobs need them; the first error stops every thread.
class JobPool {
 public:
  JobPool(const Campaign& campaign, const PluginLoader& loader, const std::vector<Config>& configs,
          const Scenarios& scenarios, const std::vector<std::int64_t>& jobs,
          std::vector<RunResult>& results)
      : campaign_(campaign),
        loader_(loader),
        configs_(configs),
        scenarios_(scenarios),
        jobs_(jobs),
        results_(results),
        total_(static_cast<std::int64_t>(jobs.size())) {}

  // Runs every job on `threads` threads, this one among them, with a progress bar on stderr if
  // `progress`. Returns the seconds since `start`; rethrows the first error, naming its job.
  double Run(int threads, bool progress, Clock::time_point start) {
    std::vector<std::thread> pool;
    for (int t = 1; t < threads; ++t) pool.emplace_back([this] { Work(); });
    std::thread bar;
    if (progress) {
      bar = std::thread([&] {
        while (done_.load() < total_ && !stop_.load()) {
          DrawProgress(done_.load(), total_, SecondsSince(start));
          std::this_thread::sleep_for(std::chrono::milliseconds(200));
        }
      });
    }
    Work();
    for (auto& t : pool) t.join();
    if (bar.joinable()) bar.join();
    const double seconds = SecondsSince(start);
    if (progress) {
      DrawProgress(done_.load(), total_, seconds);
      std::fprintf(stderr, "\n");
    }
    if (error_) Rethrow();
    return seconds;
  }

 private:
  void Work() {
    std::vector<std::unique_ptr<Chain>> chains(configs_.size() * scenarios_.files.size());
    const auto runs = static_cast<std::int64_t>(campaign_.runs.size());
    while (!stop_.load()) {
      const std::int64_t i = next_.fetch_add(1);
      if (i >= total_) break;
      const std::int64_t job = jobs_[static_cast<std::size_t>(i)];
      const auto c = static_cast<std::size_t>(job / runs);
      const auto r = static_cast<std::size_t>(job % runs);
      const std::size_t s = scenarios_.of_run[r];
      try {
        auto& chain = chains[c * scenarios_.files.size() + s];
        if (!chain) {
          const Config config = WithScenario(configs_[c], scenarios_.files[s]);
          const std::lock_guard<std::mutex> lock(build_mutex_);
          chain = Chain::Build(config, loader_);
        }
        results_[static_cast<std::size_t>(i)] = chain->Run(campaign_.runs[r].seed);
      } catch (...) {
        Fail(c, r);
      }
      done_.fetch_add(1);
    }
  }

  // Keeps the exception being handled, if it is the first, and where it happened.
  void Fail(std::size_t c, std::size_t r) {
    const std::lock_guard<std::mutex> lock(error_mutex_);
    if (!error_) {
      const BenchRun& run = campaign_.runs[r];
      error_ = std::current_exception();
      error_where_ =
          "chain " + campaign_.chains[c].name + ", run " + std::to_string(r + 1) + " (" +
          (run.scenario.empty() ? std::string("its own scenario") : run.scenario.string()) +
          ", seed " + std::to_string(run.seed) + ")";
    }
    stop_ = true;
  }

  [[noreturn]] void Rethrow() const {
    try {
      std::rethrow_exception(error_);
    } catch (const ConfigError& e) {
      throw ConfigError(error_where_ + ": " + e.what());
    } catch (const DataError& e) {
      throw DataError(error_where_ + ": " + e.what());
    } catch (const std::exception& e) {
      throw RunError(error_where_ + ": " + e.what());
    }
  }

  const Campaign& campaign_;
  const PluginLoader& loader_;
  const std::vector<Config>& configs_;
  const Scenarios& scenarios_;
  const std::vector<std::int64_t>& jobs_;
  std::vector<RunResult>& results_;
  const std::int64_t total_;
  std::atomic<std::int64_t> next_{0}, done_{0};
  std::atomic<bool> stop_{false};
  std::mutex build_mutex_, error_mutex_;
  std::exception_ptr error_;
  std::string error_where_;
};

}  // namespace

BenchResults RunCampaign(const Campaign& campaign, const PluginLoader& loader,
                         const BenchOptions& options, std::ostream& log) {
  FDI_DEMAND(options.shard_count >= 1 && options.shard_index >= 0 &&
                 options.shard_index < options.shard_count,
             "the shard lies within its count");
  const auto start = Clock::now();
  BenchResults out;
  out.campaign = campaign.name;
  out.shard_index = options.shard_index;
  out.shard_count = options.shard_count;
  out.runs = campaign.runs;

  const Scenarios scenarios = DistinctScenarios(campaign.runs);
  std::vector<Config> configs;
  for (const auto& c : campaign.chains) configs.push_back(c.config);
  const nlohmann::json trained = campaign.train
                                     ? TrainModels(campaign, loader, options, configs, log)
                                     : nlohmann::json::array();
  // What each chain is, from one build on the first scenario.
  std::vector<InputFile> inputs;
  for (std::size_t c = 0; c < configs.size(); ++c) {
    out.chains.push_back(DescribeChain(campaign.chains[c],
                                       WithScenario(configs[c], scenarios.files[0]), loader,
                                       options, campaign.train, inputs));
  }
  out.digest = campaign.Digest(inputs);
  out.target = campaign.target.empty() ? FirstFault(out.chains) : campaign.target;

  for (std::int64_t j = options.shard_index; j < campaign.jobs(); j += options.shard_count) {
    out.jobs.push_back(j);
  }
  out.results.resize(out.jobs.size());
  const int threads = ThreadCount(options.threads, static_cast<std::int64_t>(out.jobs.size()));
  JobPool pool(campaign, loader, configs, scenarios, out.jobs, out.results);
  const double seconds = pool.Run(threads, options.progress, start);
  out.provenance = {{"host", Host()},
                    {"date", UtcNow()},
                    {"fdi_version", FDI_VERSION},
                    {"threads", threads},
                    {"cores", std::thread::hardware_concurrency()},
                    {"wall_seconds", seconds},
                    {"trained", trained}};
  return out;
}

}  // namespace fdi
