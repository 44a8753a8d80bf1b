# fdi_add_plugin(NAME SOURCES src... [LIBRARIES lib...])
#
# Builds plugin NAME as the loadable module libfdi_NAME.so. NAME is the plugin's registry name,
# the one a config's `plugin =` picks; by convention it is also the plugin's folder name. This file
# is installed with fdi, so out-of-tree plugins use the same function after find_package(fdi).
#
# An object library fdi_NAME_builtin (built only when something links it) compiles the same
# sources with FDI_STATIC_PLUGIN, for tests (fdi_add_plugin_test) and benchmarks that link the
# plugin statically. In the fdi tree, the module lands in the build tree's plugin folder.
function(fdi_add_plugin name)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "" "" "SOURCES;LIBRARIES")
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "fdi_add_plugin(${name}): give its SOURCES")
  endif()
  if(NOT name MATCHES "^[a-z][a-z0-9_]*$")
    message(FATAL_ERROR "fdi_add_plugin(${name}): plugin names are snake_case")
  endif()
  set(target fdi_plugin_${name})
  add_library(${target} MODULE ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE fdi::core ${ARG_LIBRARIES})
  target_compile_definitions(${target} PRIVATE FDI_PLUGIN_NAME="${name}")
  set_target_properties(${target} PROPERTIES PREFIX "lib" OUTPUT_NAME fdi_${name}
                        CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  if(FDI_IN_TREE)
    target_link_libraries(${target} PRIVATE fdi_dev_flags)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${FDI_BUILD_PLUGIN_DIR})
    install(TARGETS ${target} LIBRARY DESTINATION ${FDI_INSTALL_PLUGIN_DIR})
  else()
    include(GNUInstallDirs)
    install(TARGETS ${target} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/fdi/plugins)
  endif()
  add_library(fdi_${name}_builtin OBJECT EXCLUDE_FROM_ALL ${ARG_SOURCES})
  target_link_libraries(fdi_${name}_builtin PUBLIC fdi::core ${ARG_LIBRARIES})
  if(FDI_IN_TREE)
    target_link_libraries(fdi_${name}_builtin PRIVATE fdi_dev_flags)
  endif()
  target_compile_definitions(fdi_${name}_builtin PRIVATE FDI_PLUGIN_NAME="${name}"
                             FDI_STATIC_PLUGIN)
endfunction()
