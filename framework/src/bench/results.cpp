// Bench results: their JSON form (a shard file, bench.json) read back, and shards merged.

#include <algorithm>
#include <utility>

#include "fdi/bench.hpp"
#include "fdi/error.hpp"
#include "fdi/json.hpp"

namespace fdi {

namespace fs = std::filesystem;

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

namespace {

// The value at `key` of `object` (which `path` names), read by `read` with the key's path.
template <class Read>
decltype(auto) Field(const nlohmann::json& object, const std::string& path, const char* key,
                     Read read) {
  return read(JsonAt(object, path, key), JsonPath(path, key));
}

std::vector<std::string> Strings(const nlohmann::json& value, const std::string& key) {
  std::vector<std::string> out;
  const nlohmann::json& items = JsonArray(value, key);
  for (std::size_t i = 0; i < items.size(); ++i) {
    out.push_back(JsonString(items[i], key + "[" + std::to_string(i) + "]"));
  }
  return out;
}

}  // namespace

BenchResults BenchResults::FromJson(const nlohmann::json& json, const std::string& origin) {
  BenchResults b;
  try {
    b.campaign = Field(json, "", "campaign", JsonString);
    if (!IsCampaignName(b.campaign)) {
      throw DataError("'campaign' holds " + JsonShown(json.at("campaign")) +
                      ", not a campaign name (letters, digits, '_', '-' and '.', not first)");
    }
    b.digest = Field(json, "", "digest", JsonString);
    const nlohmann::json& shard = JsonAt(json, "", "shard");
    b.shard_count = static_cast<int>(
        Field(shard, "shard", "count", [](const nlohmann::json& v, const std::string& key) {
          return JsonInt(v, key, 1, kMaxShards);
        }));
    b.shard_index = static_cast<int>(Field(shard, "shard", "index",
                                           [&](const nlohmann::json& v, const std::string& key) {
                                             return JsonInt(v, key, 1, b.shard_count);
                                           })) -
                    1;
    b.target = Field(json, "", "target", JsonString);
    const nlohmann::json& chains = Field(json, "", "chains", JsonArray);
    for (std::size_t i = 0; i < chains.size(); ++i) {
      const nlohmann::json& c = chains[i];
      const std::string where = "chains[" + std::to_string(i) + "]";
      b.chains.push_back(
          {Field(c, where, "name", JsonString), Field(c, where, "family", JsonString),
           Field(c, where, "sweep_key", JsonString), Field(c, where, "sweep_value", JsonString),
           Field(c, where, "faults", Strings), JsonAt(c, where, "plugins"),
           Field(c, where, "config", JsonString)});
    }
    const nlohmann::json& runs = Field(json, "", "runs", JsonArray);
    for (std::size_t i = 0; i < runs.size(); ++i) {
      const std::string where = "runs[" + std::to_string(i) + "]";
      b.runs.push_back({fs::path(Field(runs[i], where, "scenario", JsonString)),
                        Field(runs[i], where, "seed", JsonUnsigned)});
    }
    const auto total = static_cast<std::int64_t>(b.chains.size() * b.runs.size());
    const nlohmann::json& jobs = Field(json, "", "jobs", JsonArray);
    for (std::size_t i = 0; i < jobs.size(); ++i) {
      const nlohmann::json& j = jobs[i];
      const std::string where = "jobs[" + std::to_string(i) + "]";
      const auto job = Field(j, where, "job", [](const nlohmann::json& v, const std::string& key) {
        return JsonInt(v, key);
      });
      if (job < 0 || job >= total || (!b.jobs.empty() && job <= b.jobs.back())) {
        throw DataError("job " + std::to_string(job) + " is out of order or range");
      }
      b.jobs.push_back(job);
      RunResult result;
      result.seed = Field(j, where, "seed", JsonUnsigned);
      result.compute_seconds = Field(
          j, where, "compute_seconds",
          [](const nlohmann::json& v, const std::string& key) { return JsonNumber(v, key, 0.0); });
      result.metrics = MetricsSummary::FromJson(JsonAt(j, where, "metrics"), where + ".metrics");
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
                      origins.front() + " (digest " + merged.digest +
                      "): another campaign, or its configs, scenarios, data or model files "
                      "differ between the shards.");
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

}  // namespace fdi
