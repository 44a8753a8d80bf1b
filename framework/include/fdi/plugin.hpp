#pragma once

// What a plugin includes: the roles, the parameter schema, and the registration macro. A plugin
// is one class and one line at the end of its .cpp:
//
//   FDI_PLUGIN(FixedThreshold, "1.0.0", "Constant residual limits, or k times the fault-free
//   sigma")
//
// The class needs a constructor from `const fdi::Params&` and a static
// `void DeclareParams(fdi::ParamSchema&)`. The registry name is the plugin's folder name, which
// fdi_add_plugin passes as FDI_PLUGIN_NAME.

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
