#include "wiring.hpp"

#include <algorithm>
#include <bit>
#include <functional>
#include <queue>
#include <set>
#include <utility>

#include "fdi/error.hpp"
#include "sections.hpp"

namespace fdi::chain {

namespace {

std::string Join(const std::vector<std::string>& words) {
  std::string text;
  for (std::size_t i = 0; i < words.size(); ++i) {
    if (i > 0) text += ", ";
    text += words[i];
  }
  return text;
}

}  // namespace

int ChannelTable::Add(const std::string& name, ChannelKind kind, int writer,
                      const std::string& who) {
  if (const int existing = Find(name); existing >= 0) {
    throw ConfigError(who + " writes channel '" + name + "', which " +
                      writer_labels_[static_cast<std::size_t>(existing)] +
                      " writes already: every channel has one writer.");
  }
  names_.push_back(name);
  kinds_.push_back(kind);
  writers_.push_back(writer);
  writer_labels_.push_back(who);
  index_.emplace(name, static_cast<int>(names_.size()) - 1);
  return static_cast<int>(names_.size()) - 1;
}

int ChannelTable::Find(std::string_view name) const {
  const auto it = index_.find(std::string(name));
  return it == index_.end() ? -1 : it->second;
}

int Wiring::AddDecisionChannel(const std::string& name, const std::string& who) {
  const int ch = channels.Add(name, ChannelKind::kDerived, ChannelTable::kChainWriter, who);
  bus.push_back(0.0);
  history.emplace_back();
  history_mask.push_back(0);
  return ch;
}

ChannelTable ListChannels(const Plant& plant, const std::vector<const Stage*>& stages) {
  ChannelTable table;
  table.Add("t", ChannelKind::kDerived, ChannelTable::kChainWriter, "the chain (time)");
  for (const auto& decl : plant.outputs()) {
    table.Add(decl.name, decl.kind, ChannelTable::kPlantWriter, plant.who());
  }
  for (std::size_t s = 0; s < stages.size(); ++s) {
    for (const auto& decl : stages[s]->outputs()) {
      table.Add(decl.name, decl.kind, static_cast<int>(s), stages[s]->who());
    }
  }
  return table;
}

Wiring Wire(const Plant& plant, const std::vector<const Stage*>& stages, bool main_plant,
            const Config* config) {
  Wiring w;
  w.channels = ListChannels(plant, stages);
  w.plant_count = static_cast<int>(plant.outputs().size());
  int begin = w.plant_begin + w.plant_count;
  for (const Stage* stage : stages) {
    w.out_begin.push_back(begin);
    begin += static_cast<int>(stage->outputs().size());
  }
  const std::size_t n = w.channels.size();
  std::vector<int> depth(n, 0);
  for (std::size_t s = 0; s < stages.size(); ++s) {
    const Stage& stage = *stages[s];
    std::vector<Tap> taps;
    for (const auto& ref : stage.inputs()) {
      const int ch = w.channels.Find(ref.name);
      if (ch < 0) {
        const std::string where =
            config != nullptr ? ChannelOrigin(*config, stage.section(), ref.name) + ": " : "";
        throw ConfigError(where + stage.who() + " reads channel '" + ref.name + "', which " +
                          (main_plant ? "nothing in the chain" : plant.who() + " and the chain") +
                          " writes. The channels are: " + Join(w.channels.names()) + ".");
      }
      const int writer = w.channels.writer(static_cast<std::size_t>(ch));
      if (writer >= static_cast<int>(s)) {
        throw ConfigError(stage.who() + " reads channel '" + ref.name + "', written by " +
                          stages[static_cast<std::size_t>(writer)]->who() +
                          ", which runs later: the stages form a cycle.");
      }
      taps.push_back(Tap{ch, ref.delay});
      depth[static_cast<std::size_t>(ch)] =
          std::max(depth[static_cast<std::size_t>(ch)], ref.delay);
      w.warmup = std::max(w.warmup, ref.delay);
    }
    w.taps.push_back(std::move(taps));
  }
  w.history.resize(n);
  w.history_mask.assign(n, 0);
  w.tapped_out.resize(stages.size() + 1);
  for (std::size_t ch = 0; ch < n; ++ch) {
    if (depth[ch] == 0) continue;
    // A power of two, so the ring index is a mask, not a division, at every sample.
    const std::size_t size = std::bit_ceil(static_cast<std::size_t>(depth[ch]) + 1);
    w.history[ch].assign(size, 0.0);
    w.history_mask[ch] = static_cast<std::int64_t>(size) - 1;
    // Time (written by the chain) is pushed with the plant's channels.
    const int writer = std::max(w.channels.writer(ch), ChannelTable::kPlantWriter);
    w.tapped_out[static_cast<std::size_t>(writer + 1)].push_back(static_cast<int>(ch));
  }
  w.bus.assign(n, 0.0);
  return w;
}

std::vector<std::size_t> OrderStages(const std::vector<const Stage*>& stages,
                                     const ChannelTable& channels, const std::string& config_name) {
  const std::size_t n = stages.size();
  std::vector<std::set<std::size_t>> needs(n);
  for (std::size_t s = 0; s < n; ++s) {
    for (const auto& in : stages[s]->inputs()) {
      const int ch = channels.Find(in.name);
      if (ch < 0) continue;  // Wire names what is missing
      const int writer = channels.writer(static_cast<std::size_t>(ch));
      if (writer >= 0 && static_cast<std::size_t>(writer) != s) {
        needs[s].insert(static_cast<std::size_t>(writer));
      }
    }
  }
  // Kahn's algorithm: of the stages whose inputs are all placed, the lowest role goes first, and
  // of those the first in the config.
  std::vector<std::vector<std::size_t>> needed_by(n);
  std::vector<std::size_t> missing(n);
  for (std::size_t s = 0; s < n; ++s) {
    missing[s] = needs[s].size();
    for (const std::size_t d : needs[s]) needed_by[d].push_back(s);
  }
  using Key = std::pair<int, std::size_t>;  // role, position
  std::priority_queue<Key, std::vector<Key>, std::greater<>> free;
  for (std::size_t s = 0; s < n; ++s) {
    if (missing[s] == 0) free.emplace(static_cast<int>(stages[s]->role()), s);
  }
  std::vector<std::size_t> order;
  std::vector<bool> placed(n, false);
  while (!free.empty()) {
    const std::size_t pick = free.top().second;
    free.pop();
    placed[pick] = true;
    order.push_back(pick);
    for (const std::size_t s : needed_by[pick]) {
      if (--missing[s] == 0) free.emplace(static_cast<int>(stages[s]->role()), s);
    }
  }
  if (order.size() < n) {
    std::vector<std::string> stuck;
    for (std::size_t s = 0; s < n; ++s) {
      if (!placed[s]) stuck.push_back("[" + stages[s]->section() + "]");
    }
    throw ConfigError(config_name + ": the stages " + Join(stuck) +
                      " read each other's channels in a cycle.");
  }
  return order;
}

}  // namespace fdi::chain
