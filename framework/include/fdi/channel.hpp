#pragma once

#include <string>
#include <string_view>

#include "fdi/export.hpp"

namespace fdi {

/// What a channel carries. Measured channels are what a real installation records; references are
/// known set-points; truth channels (true states, `fault_<name>` flags) exist only in simulation
/// or labelled recordings and are never fed to a detection stage by the shipped chains.
enum class ChannelKind { kMeasured, kReference, kTruth, kFaultFlag, kDerived };

FDI_EXPORT const char* ChannelKindName(ChannelKind kind);

/// A channel a stage writes, as it declares it.
struct ChannelDecl {
  std::string name;
  ChannelKind kind = ChannelKind::kDerived;
  /// Standard deviation of the measurement noise, when the plant knows it (0 = unknown/none).
  double noise_std = 0.0;
};

/// A channel a stage reads: a name and a delay in samples, written `U_m[-25]` (the value 25
/// samples ago). `U_m` and `U_m[0]` are the current value.
struct FDI_EXPORT ChannelRef {
  std::string name;
  int delay = 0;

  /// Parses `name` or `name[-d]`; throws ConfigError naming `context` on bad syntax.
  static ChannelRef Parse(std::string_view text, std::string_view context);
  std::string ToString() const;
  bool operator==(const ChannelRef&) const = default;
};

/// The prefix of ground-truth fault flags: a plant writes `fault_<name>` = 1 while fault `<name>`
/// is active.
inline constexpr std::string_view kFaultFlagPrefix = "fault_";

}  // namespace fdi
