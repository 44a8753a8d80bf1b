#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "fdi/channel.hpp"
#include "fdi/config.hpp"
#include "fdi/stage.hpp"

namespace fdi::chain {

/// The channels of a chain bound to one plant: name, kind and writer of each, in bus order.
/// Add is the only way in, and it holds the rule that every channel has one writer.
class ChannelTable {
 public:
  /// Writers that are not stages.
  static constexpr int kChainWriter = -2;  // time and the decision's channels
  static constexpr int kPlantWriter = -1;

  /// Appends a channel written by `writer` (a stage index, or one of the above), described as
  /// `who` in messages; throws ConfigError when the name is taken.
  int Add(const std::string& name, ChannelKind kind, int writer, const std::string& who);
  /// The channel's index, or -1.
  int Find(std::string_view name) const;

  std::size_t size() const { return names_.size(); }
  const std::vector<std::string>& names() const { return names_; }
  ChannelKind kind(std::size_t channel) const { return kinds_[channel]; }
  int writer(std::size_t channel) const { return writers_[channel]; }

 private:
  std::vector<std::string> names_;
  std::vector<ChannelKind> kinds_;
  std::vector<int> writers_;
  std::vector<std::string> writer_labels_;
  std::unordered_map<std::string, int> index_;
};

/// A stage's read of a channel, `delay` samples back.
struct Tap {
  int channel;
  int delay;
};

/// The chain bound to one plant: names resolved to indices, the bus, and rings of past values
/// for delayed reads.
struct Wiring {
  ChannelTable channels;  // 0 is `t`
  std::vector<double> bus;
  int plant_begin = 1;
  int plant_count = 0;
  std::vector<int> out_begin;                // per stage
  std::vector<std::vector<Tap>> taps;        // per stage
  std::vector<std::vector<double>> history;  // per channel: ring of >= longest delay + 1 samples
  std::vector<std::int64_t> history_mask;    // per channel: ring size - 1 (a power of two)
  std::vector<std::vector<int>> tapped_out;  // per writer (0 = plant, s + 1 = stage s)
  int warmup = 0;                            // the longest delay read
  std::int64_t segment = 0;  // the first sample after the plant's last gap (0 without one)

  /// Starts a segment at sample k, the first after a gap: delayed reads go back to it and no
  /// further, and its warm-up begins.
  void Resume(std::int64_t k) { segment = k; }
  /// Whether sample k is in the warm-up of its segment: a delayed read reaches before the
  /// segment's first sample.
  bool warming(std::int64_t k) const { return k < segment + warmup; }
  /// Whether sample k is the first after its segment's warm-up, where the stages start afresh.
  bool warmed(std::int64_t k) const { return warmup > 0 && k == segment + warmup; }

  /// Adds a channel the chain's decision writes (no stage reads it).
  int AddDecisionChannel(const std::string& name, const std::string& who);

  /// Stores this sample's values of the channels `writer` (0 = plant, s + 1 = stage s) writes
  /// that someone reads with a delay.
  void Push(int writer, std::int64_t k) {
    for (const int ch : tapped_out[static_cast<std::size_t>(writer)]) {
      history[static_cast<std::size_t>(ch)][static_cast<std::size_t>(k & history_mask[ch])] =
          bus[static_cast<std::size_t>(ch)];
    }
  }

  /// Gathers stage `s`'s inputs at sample k into `in` (delayed reads before the first sample of
  /// its segment repeat that sample).
  void Gather(std::size_t s, std::int64_t k, std::vector<double>& in) const {
    const auto& t = taps[s];
    for (std::size_t i = 0; i < t.size(); ++i) {
      const Tap& tap = t[i];
      const auto ch = static_cast<std::size_t>(tap.channel);
      if (tap.delay == 0) {
        in[i] = bus[ch];
      } else {
        const std::int64_t at = std::max<std::int64_t>(k - tap.delay, segment);
        in[i] = history[ch][static_cast<std::size_t>(at & history_mask[ch])];
      }
    }
  }
};

/// The channels of `plant` and `stages` (in run order) in one table, each stage's outputs after
/// the plant's; throws ConfigError for a channel written twice.
ChannelTable ListChannels(const Plant& plant, const std::vector<const Stage*>& stages);

/// Wires `stages` (in run order) to `plant`: every input must be written by the plant or an
/// earlier stage. `main_plant` says whether this is the chain's [plant] (for messages); with
/// `config`, a missing channel's message starts with the file and line that name it.
Wiring Wire(const Plant& plant, const std::vector<const Stage*>& stages, bool main_plant,
            const Config* config = nullptr);

/// The run order of `stages`: each runs after the writers of the channels it reads (Kahn's
/// algorithm; among stages that may run, the earlier role and then the given order go first).
/// `channels` is ListChannels of the plant and the stages in the given order. Throws ConfigError
/// naming `config_name` for a cycle.
std::vector<std::size_t> OrderStages(const std::vector<const Stage*>& stages,
                                     const ChannelTable& channels, const std::string& config_name);

}  // namespace fdi::chain
