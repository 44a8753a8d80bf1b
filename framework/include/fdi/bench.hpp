#pragma once

// `fdi bench`: campaigns of many chains over many scenarios, run in parallel, sharded, merged and
// reported (markdown, CSV, JSON, gnuplot). Where the report and the shards go:
// fdi/bench_output.hpp.

#include <cstdint>
#include <filesystem>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "fdi/chain.hpp"
#include "fdi/config.hpp"
#include "fdi/export.hpp"
#include "fdi/io.hpp"
#include "fdi/metrics.hpp"

namespace fdi {

class PluginLoader;

/// One chain of a campaign: a config with its overrides applied. A swept chain gives one
/// BenchChain per value, named `FAMILY@VALUE`.
struct BenchChain {
  std::string name;
  std::string family;       // the [chain.NAME] it comes from
  std::string sweep_key;    // "" when not swept
  std::string sweep_value;  // the value of sweep_key at this point
  Config config;
};

/// One run: a scenario file (the plant's `scenario`, or the chain's own when empty) and a seed.
struct BenchRun {
  std::filesystem::path scenario;
  std::uint64_t seed = 0;
};

/// What to compare: chains x runs. Job j runs chain j / runs.size() on run j % runs.size().
struct FDI_EXPORT Campaign {
  std::string name;
  std::vector<BenchChain> chains;
  std::vector<BenchRun> runs;
  bool train = false;  // train the chains' models before the runs (once per distinct training)
  std::string target;  // the fault the curve and the delay plot show ("" = the first listed)

  /// Reads a campaign file ([campaign], [generator], [scenarios], [chain.NAME]); `sets` are
  /// `--set` overrides applied to every chain. Errors are ConfigError naming file:line and key.
  static Campaign FromFile(const std::filesystem::path& file, const std::vector<std::string>& sets);
  /// The campaign of `fdi bench CONFIG... --seeds S --variant V`: each config and each variant
  /// of it, on its own scenario, with each seed.
  static Campaign FromConfigs(const std::vector<std::string>& files,
                              const std::vector<std::string>& variants,
                              const std::vector<std::uint64_t>& seeds,
                              const std::vector<std::string>& sets);

  std::int64_t jobs() const {
    return static_cast<std::int64_t>(chains.size()) * static_cast<std::int64_t>(runs.size());
  }
  /// A digest of everything that decides the results, which shards must share to be merged: the
  /// chains' configs, the runs, the training, and the content of every file the chains read
  /// (`inputs`: configs and their includes, data, tables, model files) and of every scenario.
  std::string Digest(const std::vector<InputFile>& inputs) const;
};

/// Whether `file` is a campaign file (it has a [campaign] or a [chain.NAME] section) rather than
/// a chain config.
FDI_EXPORT bool IsCampaignFile(const std::filesystem::path& file);

/// Seeds: "1,2,5" or "1-10" or a mix, each seed once, at most kMaxSeeds of them. `what` names the
/// key or option in the error.
FDI_EXPORT std::vector<std::uint64_t> ParseSeeds(const std::string& text, const std::string& what);

/// Limits of a campaign: its seeds, its runs (generated and listed), its chains (configs times
/// variants, or sweep points), and the shards it is split into.
inline constexpr std::size_t kMaxSeeds = 10000000;
inline constexpr std::size_t kMaxRuns = 10000000;
inline constexpr std::size_t kMaxChains = 10000;
inline constexpr int kMaxShards = 100000;

/// The most `fdi bench merge` reads of a shard file.
inline constexpr std::uint64_t kMaxShardFileBytes = std::uint64_t{1} << 30;

/// Whether `name` can name a campaign, which names its report folder and shard files: not empty,
/// not beginning with '.', no '/' or '\', no control characters.
FDI_EXPORT bool IsCampaignName(std::string_view name);

struct BenchOptions {
  int threads = 0;  // 0: every core
  int shard_index = 0;
  int shard_count = 1;
  bool progress = false;                // a progress bar on stderr
  std::filesystem::path models_folder;  // where training writes its models (with train)
  // What the provenance calls models_folder (the report's models/ once the report is renamed
  // into place); empty: models_folder itself.
  std::filesystem::path models_label;
};

/// What a chain is, as the report needs it (from its first build).
struct BenchChainInfo {
  std::string name, family, sweep_key, sweep_value;
  std::vector<std::string> faults;  // the faults its tests indicate, in order
  nlohmann::json plugins;           // name -> version
  std::string config;               // the resolved config, as INI
};

/// The results of a campaign, or of one shard of it: one RunResult per job it ran.
struct FDI_EXPORT BenchResults {
  std::string campaign;
  std::string digest;
  int shard_index = 0;
  int shard_count = 1;
  std::vector<BenchChainInfo> chains;
  std::vector<BenchRun> runs;
  std::string target;
  std::vector<std::int64_t> jobs;  // job numbers, ascending
  std::vector<RunResult> results;  // results[i] is job jobs[i]
  nlohmann::json provenance;       // host, fdi version, threads, training

  nlohmann::json ToJson() const;
  /// Reads what ToJson wrote; errors name `origin` and what is wrong.
  static BenchResults FromJson(const nlohmann::json& json, const std::string& origin);
};

/// Runs the campaign's jobs (those of the shard) on `options.threads` threads. Each thread builds
/// its own chains; a job's result depends only on its chain and run, so any thread count gives
/// the same results (not the same compute times).
FDI_EXPORT BenchResults RunCampaign(const Campaign& campaign, const PluginLoader& loader,
                                    const BenchOptions& options, std::ostream& log);

/// Joins shards of one campaign: same digest, every job exactly once.
FDI_EXPORT BenchResults MergeShards(std::vector<BenchResults> shards,
                                    const std::vector<std::string>& origins);

/// The figures of one chain for one fault type, over all its runs.
struct BenchFigures {
  std::string chain;
  std::string fault;  // "" for a chain that met no fault
  std::int64_t runs = 0;
  std::int64_t episodes = 0;
  std::int64_t detected = 0;
  double detection_rate = 0.0;
  double median_delay_s = 0.0;  // NaN without a detection
  double p90_delay_s = 0.0;     // linear interpolation between order statistics; NaN without one
  double isolation_accuracy = 0.0;  // detected episodes isolated as their own fault; NaN if none
  /// Detected episodes whose alarm was on for at least kHeldShare of the time from their first
  /// alarm to their end (EpisodeResult::held_share); NaN if none.
  double held_rate = 0.0;
  std::int64_t false_alarms = 0;
  double fault_free_h = 0.0;
  double false_alarms_per_hour = 0.0;  // NaN without fault-free time
  double blind_share = 0.0;            // share of the run time with a gate closed
  double us_per_sample = 0.0;          // compute time (a measurement: varies run to run)
};

/// How much of an episode after its detection the alarm must cover to count as held.
inline constexpr double kHeldShare = 0.9;

/// Per chain and fault type (faults in order of first appearance), from complete results.
FDI_EXPORT std::vector<BenchFigures> ComputeFigures(const BenchResults& results);

/// The q-quantile of `values` by linear interpolation between order statistics (numpy's
/// default); NaN for no values.
FDI_EXPORT double Quantile(std::vector<double> values, double q);

/// Prints the comparison table as markdown.
FDI_EXPORT void PrintBenchTable(std::ostream& out, const std::vector<BenchFigures>& figures);

/// What one chain answered, per true fault type: episodes per fault and answer.
struct BenchConfusion {
  std::string chain;
  std::vector<std::string> faults;  // rows: the fault types of its episodes, sorted
  // Columns: the isolation labels it answered other than the four below, sorted, then
  // "unknown", "ambiguous", "not isolated" and "missed" (ConfusionAnswer).
  std::vector<std::string> answers;
  std::vector<std::vector<std::int64_t>> episodes;  // episodes[fault][answer]
};

/// What a chain answered for an episode: "missed" when it was not detected, "not isolated" when
/// it was but got no label, otherwise its isolation label (a fault, "a|b", "unknown" or
/// "ambiguous").
FDI_EXPORT std::string ConfusionAnswer(const EpisodeResult& episode);

/// Per chain, in campaign order, from complete results: counts summed over the chain's runs, so
/// they depend neither on the thread count nor on sharding.
FDI_EXPORT std::vector<BenchConfusion> ComputeConfusion(const BenchResults& results);

/// Prints one chain's confusion matrix as markdown: a row per fault, a column per answer.
FDI_EXPORT void PrintConfusionTable(std::ostream& out, const BenchConfusion& confusion);

/// How far each judged residual of one chain moves during each fault: its mean shift inside the
/// fault's episodes, in standard deviations of its fault-free values, over all the chain's runs.
struct BenchSensitivity {
  std::string chain;
  std::vector<std::string> faults;     // rows: the plant's faults, sorted
  std::vector<std::string> residuals;  // columns: the judged residuals, in test order
  // shift_sigma[fault][residual] = (mean in the fault's episodes - fault-free mean) / fault-free
  // sample standard deviation; NaN without samples in the episodes or without fault-free spread.
  std::vector<std::vector<double>> shift_sigma;
  std::vector<std::vector<std::int64_t>> samples;  // samples[fault][residual] in the episodes
  std::vector<std::int64_t> fault_free_samples;    // per residual
};

/// Per chain, in campaign order, from complete results: the runs' moments merged in job order,
/// so they depend neither on the thread count nor on sharding.
FDI_EXPORT std::vector<BenchSensitivity> ComputeSensitivity(const BenchResults& results);

/// Writes bench.md, bench.csv, bench.json, confusion.csv, sensitivity.csv, curve.csv, delays.csv,
/// the gnuplot scripts and, when gnuplot is found, curve.png, delays.png and confusion-N.png (chain
/// N, counting from 1) into `folder` (which exists). Returns what it could not do (no gnuplot), or
/// "".
FDI_EXPORT std::string WriteBenchReport(const BenchResults& results,
                                        const std::filesystem::path& folder);

}  // namespace fdi
