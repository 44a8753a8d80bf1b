# fdi_abi carries what host and every plugin must share (Eigen alignment, std::filesystem in
# Boost.DLL); it is part of the exported package, so out-of-tree plugins get it too.
add_library(fdi_abi INTERFACE)
add_library(fdi::abi ALIAS fdi_abi)
set_target_properties(fdi_abi PROPERTIES EXPORT_NAME abi)
target_compile_definitions(fdi_abi INTERFACE BOOST_DLL_USE_STD_FS)
target_compile_features(fdi_abi INTERFACE cxx_std_20)
target_link_libraries(fdi_abi INTERFACE Eigen3::Eigen Boost::headers nlohmann_json::nlohmann_json
                      ${CMAKE_DL_LIBS})

# What a plugin links (libfdi-core): the roles, parameters, channels, the network view, CSV and
# whole-file helpers, and the plugin ABI (fingerprint, the registry of compiled-in plugins).
add_library(fdi_core SHARED
  src/channel.cpp
  src/csv.cpp
  src/error.cpp
  src/io.cpp
  src/json.cpp
  src/network_view.cpp
  src/params.cpp
  src/plugin_abi.cpp
  src/scenario.cpp
  src/stage.cpp
  src/text.cpp
)
add_library(fdi::core ALIAS fdi_core)
# detail::TanhAll has an AVX-512 clone, and AVX-512 has FMA: without this, GCC would fuse some of
# its multiply-adds and the clone would no longer give the bits of the scalar Tanh.
set_source_files_properties(src/network_view.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
set_target_properties(fdi_core PROPERTIES OUTPUT_NAME fdi-core VERSION ${PROJECT_VERSION}
                      SOVERSION ${PROJECT_VERSION_MAJOR} EXPORT_NAME core)
target_include_directories(fdi_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(fdi_core PUBLIC fdi_abi PRIVATE fdi_dev_flags)

# What the host adds (libfdi): config, loader, chain and decision, runs and run folders, metrics,
# bench campaigns and their reports.
add_library(fdi SHARED
  src/bench/campaign.cpp
  src/bench/confusion.cpp
  src/bench/figures.cpp
  src/bench/output.cpp
  src/bench/report.cpp
  src/bench/results.cpp
  src/bench/runner.cpp
  src/bench/sensitivity.cpp
  src/chain/adaptation.cpp
  src/chain/chain.cpp
  src/chain/residual_tests.cpp
  src/chain/sections.cpp
  src/chain/stages.cpp
  src/chain/training.cpp
  src/chain/wiring.cpp
  src/config.cpp
  src/decision.cpp
  src/digest.cpp
  src/elf_check.cpp
  src/events.cpp
  src/loader.cpp
  src/metrics.cpp
  src/run.cpp
  src/run_folder.cpp
)
add_library(fdi::fdi ALIAS fdi)
set_target_properties(fdi PROPERTIES OUTPUT_NAME fdi VERSION ${PROJECT_VERSION}
                      SOVERSION ${PROJECT_VERSION_MAJOR} EXPORT_NAME fdi)
target_compile_definitions(fdi PRIVATE
  FDI_BUILD_PLUGIN_DIR="${FDI_BUILD_PLUGIN_DIR}"
  FDI_BUILD_LIB_DIR="$<TARGET_FILE_DIR:fdi>"
  FDI_VERSION="${PROJECT_VERSION}")
find_package(Threads REQUIRED)
target_link_libraries(fdi PUBLIC fdi_core PRIVATE Boost::program_options Threads::Threads
                      fdi_dev_flags)

# The command line tool.
add_executable(fdi_cli
  app/main.cpp
)
set_target_properties(fdi_cli PROPERTIES OUTPUT_NAME fdi
                      INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
target_link_libraries(fdi_cli PRIVATE fdi Boost::program_options fdi_dev_flags)
target_compile_definitions(fdi_cli PRIVATE FDI_VERSION="${PROJECT_VERSION}")

if(FDI_BUILD_TESTS)
  add_executable(fdi_framework_test
    test/config_test.cpp
    test/csv_test.cpp
    test/decision_test.cpp
    test/io_test.cpp
    test/json_test.cpp
    test/metrics_test.cpp
    test/network_view_test.cpp
    test/params_test.cpp
    test/scenario_test.cpp
    test/text_test.cpp
  )
  target_link_libraries(fdi_framework_test PRIVATE fdi GTest::gmock GTest::gtest_main fdi_dev_flags)
  target_include_directories(fdi_framework_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  gtest_discover_tests(fdi_framework_test DISCOVERY_TIMEOUT 60)
endif()
