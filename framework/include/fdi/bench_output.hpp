#pragma once

// Where `fdi bench` writes: the report folder (written whole, with the trained models and the
// training log), the shard file, their default names, and the scratch folder for the models of
// a run that keeps none.

#include <filesystem>
#include <memory>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "fdi/bench.hpp"
#include "fdi/export.hpp"
#include "fdi/io.hpp"

namespace fdi {

class PluginLoader;

/// "i/N" with 1 <= i <= N <= 100000, as BenchOptions' shard_index (i - 1) and shard_count (N).
/// Anything else is a ConfigError naming the text.
FDI_EXPORT std::pair<int, int> ParseShard(const std::string& text);

/// Where a shard of `campaign` is written by default: `<campaign>.shard-<i>-of-<N>.json`, with
/// i = shard_index + 1.
FDI_EXPORT std::filesystem::path DefaultShardFile(const std::string& campaign, int shard_index,
                                                  int shard_count);

/// Where the report of `campaign` is written by default: `runs/<campaign>`.
FDI_EXPORT std::filesystem::path DefaultBenchFolder(const std::string& campaign);

/// A folder of its own under the system's temporary folder (`fdi-bench-N.fdi-tmp.PID`), removed
/// with everything in it, also when the process is interrupted (Temporary); what killed
/// processes left there is removed first (RemoveLeftovers).
class FDI_EXPORT ScratchFolder {
 public:
  ScratchFolder();
  ~ScratchFolder();
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::unique_ptr<Temporary> registered_;
};

/// What a bench run or merge wrote.
struct BenchWritten {
  std::filesystem::path folder;  // the report folder; empty when none was written
  std::string problem;           // what the report could not do (no gnuplot), or ""
};

/// Runs the campaign, prints its table to `table`, and writes the report (WriteBenchReport)
/// into `folder` whole, with the trained models in its models/ and the training log in its
/// train.log. An existing folder is refused, before any run, unless `force`. With an empty
/// `folder`, only prints the table: the models are trained into a scratch folder and dropped
/// with the log. `options`' models folder and label are set here.
FDI_EXPORT BenchWritten RunBenchToFolder(const Campaign& campaign, const PluginLoader& loader,
                                         BenchOptions options, const std::filesystem::path& folder,
                                         bool force, std::ostream& table);

/// Runs the shard of `options` and writes its results (BenchResults::ToJson) to `file`, whole
/// or not at all; its models and training log are dropped. An existing file is refused, before
/// any run, unless `force`.
FDI_EXPORT BenchResults RunShardToFile(const Campaign& campaign, const PluginLoader& loader,
                                       BenchOptions options, const std::filesystem::path& file,
                                       bool force);

/// Reads the shard files, merges them (MergeShards), prints the table to `table` and writes the
/// report into `folder` (empty: DefaultBenchFolder of the campaign) whole. An existing folder is
/// refused, once the shards are read, unless `force`.
FDI_EXPORT BenchWritten MergeShardsToFolder(const std::vector<std::string>& files,
                                            const std::filesystem::path& folder, bool force,
                                            std::ostream& table);

}  // namespace fdi
