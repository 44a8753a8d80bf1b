#pragma once

// What a plugin includes: the roles, the parameter schema, and the registration macro. A plugin
// is one class and one line at the end of its .cpp. The class needs a constructor from
// `const fdi::Params&`, which declares the channels read and written (keeping the slots they
// return), and a static `void DeclareParams(fdi::ParamSchema&)`; it overrides the `Do...` hooks
// of its role (stage.hpp). The registry name is the plugin's folder name, which fdi_add_plugin
// passes as FDI_PLUGIN_NAME. The class of a whole plugin, from
// examples/out_of_tree_plugin/level_alarm.cpp:
//
//   class LevelAlarm final : public fdi::ChangeDetector {
//    public:
//     static void DeclareParams(fdi::ParamSchema& s) {
//       s.Required("input", fdi::ParamType::kString, "", "The channel watched");
//       s.Add("center", 0.0, "input unit", "The level the channel should stay near");
//       s.Add("limit", 1.0, "input unit", "Active while |input - center| exceeds this").Min(0.0);
//     }
//
//     explicit LevelAlarm(const fdi::Params& p)
//         : ChangeDetector(p),
//           x_(DeclareInput(p.GetString("input"))),
//           distance_(DeclareOutput(section() + ".distance")),
//           center_(p.GetDouble("center")),
//           limit_(p.GetDouble("limit")) {}
//
//    private:
//     bool DoUpdate(std::span<const double> in, std::span<double> out) override {
//       out[distance_] = std::abs(in[x_] - center_);
//       return out[distance_] > limit_;
//     }
//
//     fdi::InputSlot x_;
//     fdi::OutputSlot distance_;
//     double center_;
//     double limit_;
//   };
//
// and its registration, the last line of examples/out_of_tree_plugin/level_alarm.cpp:
//
//   FDI_PLUGIN(LevelAlarm, "1.0.0", "Active while |input - center| > limit (out-of-tree example)")

#include "fdi/error.hpp"
#include "fdi/plugin_abi.hpp"

#ifndef FDI_PLUGIN_NAME
#error "FDI_PLUGIN_NAME is not defined: build plugins with fdi_add_plugin(name SOURCES ...)"
#endif

#define FDI_PLUGIN_COMMON_(Class, plugin_version, plugin_description)                            \
  namespace {                                                                                    \
  const ::fdi::PluginInfo& FdiPluginInfo() {                                                     \
    static const ::fdi::PluginInfo info{                                                         \
        FDI_ABI_VERSION, FDI_BUILD_FINGERPRINT, ::fdi::detail::RoleOf<Class>(), FDI_PLUGIN_NAME, \
        plugin_version,  plugin_description,    &Class::DeclareParams};                          \
    return info;                                                                                 \
  }                                                                                              \
  ::fdi::Stage* FdiPluginCreate(const ::fdi::Params& params) {                                   \
    return new Class(params);                                                                    \
  }                                                                                              \
  }

#if defined(FDI_STATIC_PLUGIN)
#define FDI_PLUGIN(Class, plugin_version, plugin_description)                       \
  FDI_PLUGIN_COMMON_(Class, plugin_version, plugin_description)                     \
  namespace {                                                                       \
  const ::fdi::detail::StaticRegistration kFdiStaticRegistration{&FdiPluginInfo,    \
                                                                 &FdiPluginCreate}; \
  }
#else
#include <boost/dll/alias.hpp>
#define FDI_PLUGIN(Class, plugin_version, plugin_description)   \
  FDI_PLUGIN_COMMON_(Class, plugin_version, plugin_description) \
  BOOST_DLL_ALIAS(FdiPluginInfo, fdi_plugin_info)               \
  BOOST_DLL_ALIAS(FdiPluginCreate, fdi_plugin_create)
#endif
