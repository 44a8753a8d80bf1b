# The per-sample cost of a chain of the five first plugins loaded as plugins (libfdi_NAME.so from
# the build tree's plugin folder) against the same classes linked in (fdi_NAME_builtin). See
# README.md here.

set(FDI_BENCH_PLUGINS csv_replay linear difference fixed_threshold two_sided_cusum)

add_executable(fdi_chain_bench chain_bench.cpp)
target_link_libraries(fdi_chain_bench PRIVATE fdi::fdi benchmark::benchmark fdi_dev_flags)
foreach(plugin IN LISTS FDI_BENCH_PLUGINS)
  # The object files of the static peer, registered in the built-in registry when linked.
  target_link_libraries(fdi_chain_bench PRIVATE fdi_${plugin}_builtin)
  # The loadable modules of the plugin peer.
  add_dependencies(fdi_chain_bench fdi_plugin_${plugin})
endforeach()
target_compile_definitions(fdi_chain_bench PRIVATE
  FDI_BUILD_PLUGIN_DIR_FOR_BENCH="${FDI_BUILD_PLUGIN_DIR}")

# Samples per second of the ship_propulsion plant (noise on and off, substeps 1 and 2), made
# through the built-in registry (fdi_ship_propulsion_builtin). See ship_bench.cpp.
add_executable(ship_bench ship_bench.cpp)
target_link_libraries(ship_bench PRIVATE fdi::fdi benchmark::benchmark fdi_dev_flags
                      fdi_ship_propulsion_builtin)

# Samples per second of the three_tank plant against its physics driven by a hand loop. See
# three_tank_bench.cpp.
add_executable(three_tank_bench three_tank_bench.cpp)
target_link_libraries(three_tank_bench PRIVATE fdi::fdi benchmark::benchmark fdi_dev_flags
                      fdi_three_tank_builtin)
target_include_directories(three_tank_bench PRIVATE ${PROJECT_SOURCE_DIR}/plants/three_tank)

foreach(bench fdi_chain_bench ship_bench three_tank_bench)
  target_include_directories(${bench} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
endforeach()

# A benchmark of a ship chain of examples/ship, its plugins loaded from the build tree's plugin
# folder (which building the benchmark builds).
function(fdi_add_ship_chain_bench name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "PLUGINS")
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE fdi::fdi benchmark::benchmark fdi_dev_flags)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  foreach(plugin IN LISTS arg_PLUGINS)
    add_dependencies(${name} fdi_plugin_${plugin})
  endforeach()
  target_compile_definitions(${name} PRIVATE
    FDI_BUILD_PLUGIN_DIR_FOR_BENCH="${FDI_BUILD_PLUGIN_DIR}"
    FDI_SHIP_EXAMPLES_FOR_BENCH="${PROJECT_SOURCE_DIR}/examples/ship")
endfunction()

# The paper's method (examples/ship/paper.ini): the Lemma-1 bounds box, vertices and exact on
# their own (bounds.cpp linked in through fdi_lemma1_threshold_builtin), and the whole chain
# against its plant. See paper_bench.cpp.
fdi_add_ship_chain_bench(paper_bench
  PLUGINS ship_propulsion mlp difference lemma1_threshold adaptive_cusum)
target_link_libraries(paper_bench PRIVATE fdi_lemma1_threshold_builtin)
target_include_directories(paper_bench PRIVATE ${PROJECT_SOURCE_DIR}/detectors/lemma1_threshold)

# The ship's residual bank (examples/ship/isolation.ini) against its plant. See bank_bench.cpp.
fdi_add_ship_chain_bench(bank_bench PLUGINS ship_propulsion mlp difference two_sided_cusum)

# The time to build a chain against its number of sections, its complexity fitted (see
# wiring_bench.cpp).
add_executable(wiring_bench wiring_bench.cpp)
target_link_libraries(wiring_bench PRIVATE fdi::fdi benchmark::benchmark fdi_dev_flags
                      fdi_csv_replay_builtin fdi_difference_builtin)
target_include_directories(wiring_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
