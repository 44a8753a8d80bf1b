// Where `fdi bench` writes: shard names, default folders, the scratch folder for models that are
// not kept, and runs and merges written whole into their report folder or shard file.

#include "fdi/bench_output.hpp"

#include <optional>
#include <sstream>
#include <system_error>

#include "fdi/error.hpp"
#include "fdi/io.hpp"
#include "fdi/json.hpp"
#include "fdi/params.hpp"
#include "fdi/run_folder.hpp"
#include "fdi/text.hpp"

namespace fdi {

namespace fs = std::filesystem;

namespace {

BenchResults ReadShardFile(const std::string& file) {
  return BenchResults::FromJson(ParseJson(ReadTextFile(file, kMaxShardFileBytes), file), file);
}

bool IsShardFile(const fs::path& file) {
  try {
    ReadShardFile(file.string());
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

// Prints the table of complete results, writes the report into the run folder and commits it.
BenchWritten Report(const BenchResults& results, RunFolder& run, std::ostream& table) {
  PrintBenchTable(table, ComputeFigures(results));
  BenchWritten written{run.target(), WriteBenchReport(results, run.File(""))};
  run.Commit();
  return written;
}

}  // namespace

std::pair<int, int> ParseShard(const std::string& text) {
  const auto slash = text.find('/');
  const auto i = parse::Int(text.substr(0, slash));
  const auto n = slash == std::string::npos ? std::nullopt : parse::Int(text.substr(slash + 1));
  if (!i || !n || *n < 1 || *i < 1 || *i > *n || *n > kMaxShards) {
    throw ConfigError("--shard " + Quote(text) + ": expected i/N with 1 <= i <= N, e.g. 2/8.");
  }
  return {static_cast<int>(*i) - 1, static_cast<int>(*n)};
}

fs::path DefaultShardFile(const std::string& campaign, int shard_index, int shard_count) {
  return campaign + ".shard-" + std::to_string(shard_index + 1) + "-of-" +
         std::to_string(shard_count) + ".json";
}

fs::path DefaultBenchFolder(const std::string& campaign) {
  return fs::path("runs") / campaign;
}

ScratchFolder::ScratchFolder() {
  std::error_code ec;
  const fs::path temp = fs::temp_directory_path(ec);
  RemoveLeftovers(temp);
  for (int n = 0; n < 1000 && path_.empty(); ++n) {
    const fs::path candidate = Sibling(temp / ("fdi-bench-" + std::to_string(n)), "tmp");
    registered_ = std::make_unique<Temporary>(candidate);
    if (fs::create_directory(candidate, ec)) path_ = candidate;
  }
  if (path_.empty()) {
    throw RunError("Cannot create a folder under " + temp.string() + ": " + ec.message() + ".");
  }
  WriteFileAtomically(path_ / kFolderMarker, "Scratch folder of fdi bench.\n");
}

ScratchFolder::~ScratchFolder() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

BenchWritten RunBenchToFolder(const Campaign& campaign, const PluginLoader& loader,
                              BenchOptions options, const fs::path& folder, bool force,
                              std::ostream& table) {
  std::ostringstream training;
  if (folder.empty()) {
    const ScratchFolder models;
    options.models_folder = models.path();
    PrintBenchTable(table, ComputeFigures(RunCampaign(campaign, loader, options, training)));
    return {};
  }
  // The report folder is written whole at the end; the trained models go into its models/.
  RunFolder run(folder, force);
  options.models_folder = fs::absolute(run.File("models"));
  options.models_label = fs::absolute(run.target() / "models");
  // Training figures go to train.log in the folder: the log stream stays silent.
  const BenchResults results = RunCampaign(campaign, loader, options, training);
  if (!training.str().empty()) WriteFileAtomically(run.File("train.log"), training.str());
  return Report(results, run, table);
}

BenchResults RunShardToFile(const Campaign& campaign, const PluginLoader& loader,
                            BenchOptions options, const fs::path& file, bool force) {
  CheckReplace("The shard file", file, force, IsShardFile(file), "a shard file of fdi bench");
  RemoveLeftovers(file.has_parent_path() ? file.parent_path() : fs::path("."));
  const ScratchFolder models;  // a shard's models are not kept
  options.models_folder = models.path();
  std::ostringstream training;  // a shard's training log is dropped with its models
  BenchResults results = RunCampaign(campaign, loader, options, training);
  WriteFileAtomically(file, results.ToJson().dump(1) + "\n");
  return results;
}

BenchWritten MergeShardsToFolder(const std::vector<std::string>& files, const fs::path& folder,
                                 bool force, std::ostream& table) {
  std::vector<BenchResults> shards;
  for (const auto& file : files) shards.push_back(ReadShardFile(file));
  const BenchResults merged = MergeShards(std::move(shards), files);
  RunFolder run(folder.empty() ? DefaultBenchFolder(merged.campaign) : folder, force);
  return Report(merged, run, table);
}

}  // namespace fdi
