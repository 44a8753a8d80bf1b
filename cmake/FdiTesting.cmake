# fdi_add_plugin_test(NAME SOURCES test.cpp...)
#
# A GoogleTest executable for plugin NAME: links the plugin's sources compiled in
# (fdi_NAME_builtin), so the test reaches the plugin through PluginLoader::BuiltIn() and the same
# schema and factory the loaded library uses.
function(fdi_add_plugin_test name)
  if(NOT FDI_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(PARSE_ARGV 1 ARG "" "" "SOURCES;LIBRARIES")
  add_executable(${name}_test ${ARG_SOURCES})
  target_link_libraries(${name}_test PRIVATE fdi_${name}_builtin fdi::fdi GTest::gmock GTest::gtest_main
                        fdi_dev_flags ${ARG_LIBRARIES})
  target_include_directories(${name}_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  gtest_discover_tests(${name}_test DISCOVERY_TIMEOUT 60
                       WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
endfunction()
