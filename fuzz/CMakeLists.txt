# libFuzzer harnesses of fdi's parsers (see README.md). Built by the `fuzz` preset: Clang, with
# AddressSanitizer and UndefinedBehaviorSanitizer, every finding fatal.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "FDI_FUZZ needs Clang for libFuzzer; configure with `cmake --preset fuzz`.")
endif()

set(FDI_FUZZ_SANITIZERS address,undefined)
set(FDI_FUZZ_FLAGS -fno-sanitize-recover=all -fno-omit-frame-pointer)

# The parsers and what they use, compiled here with the fuzzer's coverage instrumentation rather
# than linked from the shared libraries of a normal build.
add_library(fdi_fuzz_parsers STATIC
  ${PROJECT_SOURCE_DIR}/framework/src/channel.cpp
  ${PROJECT_SOURCE_DIR}/framework/src/config.cpp
  ${PROJECT_SOURCE_DIR}/framework/src/csv.cpp
  ${PROJECT_SOURCE_DIR}/framework/src/error.cpp
  ${PROJECT_SOURCE_DIR}/framework/src/io.cpp
  ${PROJECT_SOURCE_DIR}/framework/src/json.cpp
  ${PROJECT_SOURCE_DIR}/framework/src/network_view.cpp
  ${PROJECT_SOURCE_DIR}/framework/src/params.cpp
  ${PROJECT_SOURCE_DIR}/framework/src/scenario.cpp
  ${PROJECT_SOURCE_DIR}/framework/src/text.cpp
  ${PROJECT_SOURCE_DIR}/plants/ship_propulsion/scenario.cpp
  ${PROJECT_SOURCE_DIR}/plugins/linear/model_file.cpp
  ${PROJECT_SOURCE_DIR}/plugins/mlp/model_file.cpp
  ${PROJECT_SOURCE_DIR}/plugins/mlp/network.cpp
)
target_include_directories(fdi_fuzz_parsers PUBLIC ${PROJECT_SOURCE_DIR}/framework/include
                           ${PROJECT_SOURCE_DIR})
target_compile_options(fdi_fuzz_parsers PUBLIC -fsanitize=fuzzer-no-link,${FDI_FUZZ_SANITIZERS}
                       ${FDI_FUZZ_FLAGS})
# A CSV read buffer of 64 bytes rather than 1 MiB: short inputs reach the refills, and no input
# allocates (and clears) a megabyte.
target_compile_definitions(fdi_fuzz_parsers PRIVATE FDI_CSV_BUFFER_SIZE=64)
target_link_libraries(fdi_fuzz_parsers PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
                      Boost::program_options PRIVATE fdi_dev_flags)

# fdi_add_fuzzer(NAME): the harness NAME_fuzzer.cpp as the executable fuzz_NAME.
function(fdi_add_fuzzer name)
  add_executable(fuzz_${name} ${name}_fuzzer.cpp)
  target_link_libraries(fuzz_${name} PRIVATE fdi_fuzz_parsers fdi_dev_flags)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,${FDI_FUZZ_SANITIZERS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,${FDI_FUZZ_SANITIZERS})
endfunction()

fdi_add_fuzzer(config)
fdi_add_fuzzer(scenario)
fdi_add_fuzzer(csv)
fdi_add_fuzzer(model_file)
