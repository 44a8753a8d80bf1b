#pragma once

#include <optional>
#include <string_view>

#include "fdi/config.hpp"
#include "fdi/stage.hpp"

namespace fdi::chain {

/// A kind of config section: `[plant]` (unnamed) or `[model.NAME]` (named), and the role of the
/// stage it opens, if it opens one.
struct SectionKind {
  std::string_view prefix;
  bool named;
  std::optional<Role> role;
};

/// Every section a chain config may hold, in the order the chain reads them. `[scenario]` belongs
/// to plants whose `scenario =` names the config file itself.
inline constexpr SectionKind kSectionKinds[] = {
    {"plant", false, Role::kPlant},
    {"run", false, std::nullopt},
    {"train", false, std::nullopt},
    {"scenario", false, std::nullopt},
    {"decision", false, std::nullopt},
    {"model", true, Role::kModel},
    {"residual", true, Role::kResidualGenerator},
    {"threshold", true, Role::kThreshold},
    {"detector", true, Role::kChangeDetector},
    {"test", true, std::nullopt},
    {"data", true, Role::kPlant},
    {"adapt", true, std::nullopt},
};

/// Throws ConfigError for the first section of `config` that is not of a known kind, with the
/// nearest known prefix as a suggestion.
void CheckSections(const Config& config);

/// Where `[section]` of `config` names `channel` in a value ("chain.ini:12"): the first key whose
/// value holds it as a word (with or without a delay, `U_m[-25]`), or else where the section
/// starts (a default named it).
std::string ChannelOrigin(const Config& config, std::string_view section, std::string_view channel);

/// The framework's own sections.
const ParamSchema& RunSchema();
const ParamSchema& TrainSchema();
const ParamSchema& TestSchema();
const ParamSchema& DecisionSchema();

}  // namespace fdi::chain
