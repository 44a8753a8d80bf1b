#include "fdi/plugin_abi.hpp"

namespace fdi {

const char* HostFingerprint() {
  return FDI_BUILD_FINGERPRINT;
}

namespace detail {

std::map<std::string, BuiltInPlugin, std::less<>>& BuiltInRegistry() {
  static std::map<std::string, BuiltInPlugin, std::less<>> registry;
  return registry;
}

StaticRegistration::StaticRegistration(PluginInfoFunction* info, PluginCreateFunction* create) {
  BuiltInRegistry()[info().name] = BuiltInPlugin{info, create};
}

}  // namespace detail

}  // namespace fdi
