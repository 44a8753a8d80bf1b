#pragma once

// A chain of an example config trained briefly, for the end-to-end tests of the residual banks.

#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "fdi/chain.hpp"
#include "fdi/config.hpp"
#include "fdi/loader.hpp"
#include "temp_dir.hpp"

namespace fdi::test {

/// The chain of the config `file` from the plugins compiled into the test, with the file of each
/// model of `models` in `dir` and a short training (one restart, `epochs` epochs).
inline std::unique_ptr<Chain> BuildBriefly(const std::filesystem::path& file,
                                           const std::vector<std::string>& models,
                                           const TempDir& dir, int epochs = 80) {
  static const PluginLoader loader = PluginLoader::BuiltIn();
  Config config = Config::FromFile(file);
  for (const std::string& m : models) {
    config.Override(m + ".file=" + (dir / (m + ".json")).string());
    config.Override(m + ".restarts=1");
    config.Override(m + ".epochs=" + std::to_string(epochs));
  }
  return Chain::Build(config, loader);
}

/// That chain trained (its log dropped), then built again from the model files it wrote.
inline std::unique_ptr<Chain> TrainBriefly(const std::filesystem::path& file,
                                           const std::vector<std::string>& models,
                                           const TempDir& dir) {
  {
    auto chain = BuildBriefly(file, models, dir);
    std::ostringstream log;
    chain->Train(log);
  }
  return BuildBriefly(file, models, dir);
}

}  // namespace fdi::test
