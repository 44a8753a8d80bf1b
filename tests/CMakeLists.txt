# End-to-end and cross-plugin tests: the loader's failure catalogue, unloading, full chains, the
# command line, the installed package with an out-of-tree plugin, and memory on long replays.

# Test-only plugins live in their own folder, never on the default search path, never installed.
set(FDI_TEST_PLUGIN_DIR ${CMAKE_CURRENT_BINARY_DIR}/test_plugins)
function(fdi_add_test_plugin name file registered)
  add_library(fdi_test_plugin_${name} MODULE plugins/${file})
  target_link_libraries(fdi_test_plugin_${name} PRIVATE fdi::core fdi_dev_flags)
  target_compile_definitions(fdi_test_plugin_${name} PRIVATE FDI_PLUGIN_NAME="${registered}"
                             ${ARGN})
  set_target_properties(fdi_test_plugin_${name} PROPERTIES PREFIX "lib" OUTPUT_NAME fdi_${name}
                        LIBRARY_OUTPUT_DIRECTORY ${FDI_TEST_PLUGIN_DIR})
endfunction()
fdi_add_test_plugin(thrower thrower.cpp thrower)
fdi_add_test_plugin(schema_thrower thrower.cpp schema_thrower FDI_THROWER_IN_SCHEMA)
fdi_add_test_plugin(bad_abi bad_abi.cpp bad_abi FDI_ABI_VERSION=999)
fdi_add_test_plugin(misnamed misnamed.cpp something_else)
fdi_add_test_plugin(bad_fingerprint bad_fingerprint.cpp bad_fingerprint)
add_library(fdi_test_plugin_no_symbol MODULE plugins/no_symbol.cpp)
set_target_properties(fdi_test_plugin_no_symbol PROPERTIES PREFIX "lib" OUTPUT_NAME fdi_no_symbol
                      LIBRARY_OUTPUT_DIRECTORY ${FDI_TEST_PLUGIN_DIR})
set(FDI_TEST_PLUGINS fdi_test_plugin_thrower fdi_test_plugin_schema_thrower fdi_test_plugin_bad_abi
    fdi_test_plugin_misnamed fdi_test_plugin_bad_fingerprint fdi_test_plugin_no_symbol)
set(FDI_SHIPPED_PLUGINS fdi_plugin_csv_replay fdi_plugin_linear fdi_plugin_difference
    fdi_plugin_fixed_threshold fdi_plugin_two_sided_cusum fdi_plugin_mlp fdi_plugin_lemma1_threshold
    fdi_plugin_adaptive_cusum fdi_plugin_page_hinkley fdi_plugin_glr fdi_plugin_never_alarm
    fdi_plugin_always_alarm)

add_executable(fdi_loader_test loader_test.cpp damaged_library_test.cpp)
target_link_libraries(fdi_loader_test PRIVATE fdi GTest::gmock GTest::gtest_main fdi_dev_flags)
target_include_directories(fdi_loader_test PRIVATE support)
target_compile_definitions(fdi_loader_test PRIVATE
  FDI_TEST_PLUGIN_DIR="${FDI_TEST_PLUGIN_DIR}" FDI_SHIPPED_PLUGIN_DIR="${FDI_BUILD_PLUGIN_DIR}")
add_dependencies(fdi_loader_test ${FDI_TEST_PLUGINS} ${FDI_SHIPPED_PLUGINS})
gtest_discover_tests(fdi_loader_test DISCOVERY_TIMEOUT 60)

# misbehaving_threshold: a test-only threshold compiled into the chain test, never a module.
add_library(fdi_misbehaving_threshold_builtin OBJECT EXCLUDE_FROM_ALL
            plugins/misbehaving_threshold.cpp)
target_link_libraries(fdi_misbehaving_threshold_builtin PUBLIC fdi::core PRIVATE fdi_dev_flags)
target_compile_definitions(fdi_misbehaving_threshold_builtin PRIVATE
                           FDI_PLUGIN_NAME="misbehaving_threshold" FDI_STATIC_PLUGIN)
add_executable(fdi_chain_test chain_test.cpp sensitivity_test.cpp adaptation_test.cpp)
target_link_libraries(fdi_chain_test PRIVATE fdi GTest::gmock GTest::gtest_main fdi_dev_flags
  fdi_csv_replay_builtin fdi_linear_builtin fdi_difference_builtin fdi_fixed_threshold_builtin
  fdi_two_sided_cusum_builtin fdi_misbehaving_threshold_builtin fdi_mlp_builtin)
target_include_directories(fdi_chain_test PRIVATE support)
gtest_discover_tests(fdi_chain_test DISCOVERY_TIMEOUT 60)

# What the role bases own for their plugins, and the header comments' examples: excerpts of
# examples/out_of_tree_plugin/level_alarm.cpp, compiled in here as a static plugin.
add_library(fdi_level_alarm_builtin OBJECT
            ${PROJECT_SOURCE_DIR}/examples/out_of_tree_plugin/level_alarm.cpp)
target_link_libraries(fdi_level_alarm_builtin PUBLIC fdi::fdi PRIVATE fdi_dev_flags)
target_compile_definitions(fdi_level_alarm_builtin PRIVATE FDI_PLUGIN_NAME="level_alarm"
                           FDI_STATIC_PLUGIN)
add_executable(fdi_stage_test stage_test.cpp)
target_link_libraries(fdi_stage_test PRIVATE fdi GTest::gmock GTest::gtest_main fdi_dev_flags
  fdi_level_alarm_builtin)
target_include_directories(fdi_stage_test PRIVATE support)
target_compile_definitions(fdi_stage_test PRIVATE FDI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(fdi_stage_test DISCOVERY_TIMEOUT 60)

# The paper's chain (examples/ship/paper.ini) trained and run on a shortened test scenario.
add_executable(fdi_paper_chain_test paper_chain_test.cpp)
target_link_libraries(fdi_paper_chain_test PRIVATE fdi GTest::gtest_main fdi_dev_flags
  fdi_ship_propulsion_builtin fdi_mlp_builtin fdi_difference_builtin fdi_lemma1_threshold_builtin
  fdi_adaptive_cusum_builtin)
target_include_directories(fdi_paper_chain_test PRIVATE support)
target_compile_definitions(fdi_paper_chain_test PRIVATE FDI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(fdi_paper_chain_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

# The ship's residual bank (examples/ship/isolation.ini) trained briefly and run on its test
# scenario. Not under the sanitizers: unoptimised, its training and 100 calibration hours take
# tens of minutes there.
if(NOT FDI_SANITIZE)
  add_executable(fdi_bank_chain_test bank_chain_test.cpp)
  target_link_libraries(fdi_bank_chain_test PRIVATE fdi GTest::gtest_main fdi_dev_flags
    fdi_ship_propulsion_builtin fdi_mlp_builtin fdi_difference_builtin
    fdi_two_sided_cusum_builtin)
  target_include_directories(fdi_bank_chain_test PRIVATE support)
  target_compile_definitions(fdi_bank_chain_test PRIVATE FDI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(fdi_bank_chain_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

  # The three-tank residual bank (examples/three_tank/bank.ini), the same way.
  add_executable(fdi_three_tank_bank_test three_tank_bank_test.cpp)
  target_link_libraries(fdi_three_tank_bank_test PRIVATE fdi GTest::gtest_main fdi_dev_flags
    fdi_three_tank_builtin fdi_mlp_builtin fdi_difference_builtin fdi_two_sided_cusum_builtin)
  target_include_directories(fdi_three_tank_bank_test PRIVATE support)
  target_compile_definitions(fdi_three_tank_bank_test PRIVATE
    FDI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(fdi_three_tank_bank_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endif()

# fdi bench campaigns: figures, confusion matrices, dummies, thread counts, shards, the report
# folder (ship plant, linear model).
add_executable(fdi_bench_test bench_test.cpp bench_output_test.cpp bench_confusion_test.cpp)
target_link_libraries(fdi_bench_test PRIVATE fdi GTest::gmock GTest::gtest_main fdi_dev_flags
  fdi_ship_propulsion_builtin fdi_linear_builtin fdi_difference_builtin fdi_fixed_threshold_builtin
  fdi_two_sided_cusum_builtin fdi_never_alarm_builtin fdi_always_alarm_builtin)
target_include_directories(fdi_bench_test PRIVATE support)
gtest_discover_tests(fdi_bench_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)

add_executable(fdi_cli_test cli_test.cpp)
target_link_libraries(fdi_cli_test PRIVATE fdi GTest::gmock GTest::gtest_main fdi_dev_flags)
target_include_directories(fdi_cli_test PRIVATE support)
target_compile_definitions(fdi_cli_test PRIVATE FDI_EXE="$<TARGET_FILE:fdi_cli>"
  FDI_TEST_PLUGIN_DIR="${FDI_TEST_PLUGIN_DIR}" FDI_SHIPPED_PLUGIN_DIR="${FDI_BUILD_PLUGIN_DIR}"
  FDI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(fdi_cli_test fdi_cli ${FDI_TEST_PLUGINS} ${FDI_SHIPPED_PLUGINS}
                 fdi_plugin_ship_propulsion)
gtest_discover_tests(fdi_cli_test DISCOVERY_TIMEOUT 60)

# The repository stands on its own: licence, citation, no reference outside the tree, every
# Markdown link resolves.
add_test(NAME RepositoryStandsOnItsOwn
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/repository_test.sh ${PROJECT_SOURCE_DIR})

# Plugins link the core library only, never the host.
add_test(NAME PluginsNeedOnlyTheCoreLibrary
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/plugins_need_core_test.sh ${FDI_BUILD_PLUGIN_DIR}
                 ${FDI_TEST_PLUGIN_DIR})

# Peak memory of a child process, for the long-replay test.
add_executable(fdi_peak_rss tools/peak_rss.cpp)
add_test(NAME ReplayMemoryIsFlat
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/memory_flat_test.sh $<TARGET_FILE:fdi_cli>
                 $<TARGET_FILE:fdi_peak_rss> ${CMAKE_CURRENT_BINARY_DIR}/memory 2000000)

# What a user's machine must never see: one test per class of defect (tests/reliability_test.sh).
foreach(class user_data interrupted plugins unbounded consistency errors)
  add_test(NAME Reliability.${class}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reliability_test.sh ${class} $<TARGET_FILE:fdi_cli>
                   ${CMAKE_CURRENT_BINARY_DIR}/reliability/${class} ${FDI_BUILD_PLUGIN_DIR})
endforeach()

# The installed package: install this build to a temporary prefix, build the out-of-tree plugin
# against it with find_package(fdi), load it with the installed fdi. Not under the sanitizers
# (an uninstrumented plugin in an instrumented host tells nothing).
if(NOT FDI_SANITIZE)
  add_test(NAME OutOfTreePluginBuildsAgainstInstall
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/out_of_tree_test.sh ${CMAKE_BINARY_DIR}
                   ${PROJECT_SOURCE_DIR}/examples/out_of_tree_plugin
                   ${CMAKE_CURRENT_BINARY_DIR}/out_of_tree ${CMAKE_GENERATOR})
  set_tests_properties(OutOfTreePluginBuildsAgainstInstall PROPERTIES TIMEOUT 600)
endif()
