#include "fdi/channel.hpp"

#include <cctype>

#include "fdi/error.hpp"
#include "fdi/params.hpp"
#include "fdi/text.hpp"

namespace fdi {

const char* ChannelKindName(ChannelKind kind) {
  switch (kind) {
    case ChannelKind::kMeasured: return "measured";
    case ChannelKind::kReference: return "reference";
    case ChannelKind::kTruth: return "truth";
    case ChannelKind::kFaultFlag: return "fault flag";
    case ChannelKind::kDerived: return "derived";
  }
  return "?";
}

namespace {
bool ValidName(std::string_view name) {
  if (name.empty()) return false;
  for (const char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '.' || c == '-')) {
      return false;
    }
  }
  return true;
}
}  // namespace

ChannelRef ChannelRef::Parse(std::string_view text, std::string_view context) {
  const std::string t = parse::Trim(text);
  const auto bad = [&](const std::string& why) {
    return ConfigError(std::string(context) + ": channel " + Quote(t) + " " + why +
                       " (write a name such as U_m, or a delayed tap such as U_m[-25]).");
  };
  const auto open = t.find('[');
  if (open == std::string::npos) {
    if (!ValidName(t)) throw bad("is not a valid channel name");
    return ChannelRef{t, 0};
  }
  if (t.back() != ']') throw bad("has a '[' without a closing ']'");
  const std::string name = t.substr(0, open);
  const auto delay = parse::Int(std::string_view(t).substr(open + 1, t.size() - open - 2));
  if (!ValidName(name)) throw bad("is not a valid channel name");
  if (!delay) throw bad("has a delay that is not an integer");
  if (*delay > 0) throw bad("looks into the future: delays are written as negative offsets");
  if (*delay < -1000000) throw bad("has a delay over one million samples");
  return ChannelRef{name, static_cast<int>(-*delay)};
}

std::string ChannelRef::ToString() const {
  return delay == 0 ? name : name + "[-" + std::to_string(delay) + "]";
}

}  // namespace fdi
