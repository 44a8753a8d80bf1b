# fdi_add_plugin_test(NAME SOURCES test.cpp... [LIBRARIES lib...])
#
# A GoogleTest executable NAME_test for plugin NAME, registered with CTest: links the plugin's
# sources compiled in (fdi_NAME_builtin), so the test reaches the plugin through
# PluginLoader::BuiltIn() (fdi/testkit.hpp's MakeStage) with the schema and factory the loaded
# library has. This file is installed with fdi: out of the fdi tree it finds GoogleTest itself
# and does nothing without it; in the tree it follows FDI_BUILD_TESTS.
function(fdi_add_plugin_test name)
  if(FDI_IN_TREE)
    if(NOT FDI_BUILD_TESTS)
      return()
    endif()
  else()
    find_package(GTest QUIET)
    if(NOT GTest_FOUND)
      message(STATUS "fdi_add_plugin_test(${name}): GoogleTest not found, no test")
      return()
    endif()
    include(GoogleTest)
  endif()
  cmake_parse_arguments(PARSE_ARGV 1 ARG "" "" "SOURCES;LIBRARIES")
  add_executable(${name}_test ${ARG_SOURCES})
  target_link_libraries(${name}_test PRIVATE fdi_${name}_builtin fdi::fdi GTest::gmock
                        GTest::gtest_main ${ARG_LIBRARIES})
  if(FDI_IN_TREE)
    target_link_libraries(${name}_test PRIVATE fdi_dev_flags)
    target_include_directories(${name}_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  endif()
  gtest_discover_tests(${name}_test DISCOVERY_TIMEOUT 60
                       WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
endfunction()
