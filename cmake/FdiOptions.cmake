# Build options. Warnings and sanitizers are options (and presets), never forced on consumers of
# the installed package.
option(FDI_BUILD_TESTS "Build the test suite" ON)
option(FDI_BUILD_BENCH "Build the benchmarks" ON)
option(FDI_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(FDI_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FDI_FUZZ "Build only the libFuzzer harnesses of fuzz/ (needs Clang)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_VISIBILITY_INLINES_HIDDEN ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Flags for the targets of this repository only (the framework, its plugins, tests, benches).
add_library(fdi_dev_flags INTERFACE)
target_compile_options(fdi_dev_flags INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wconversion
                       -Wno-sign-conversion)
# GCC 12 reports -Wrestrict on std::string concatenation at -O3 (GCC bug 105651, a false
# positive inside libstdc++); it is fixed in GCC 13.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(fdi_dev_flags INTERFACE -Wno-restrict)
endif()
if(FDI_WARNINGS_AS_ERRORS)
  target_compile_options(fdi_dev_flags INTERFACE -Werror)
endif()
if(FDI_SANITIZE)
  target_compile_options(fdi_dev_flags INTERFACE -fsanitize=address,undefined
                         -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(fdi_dev_flags INTERFACE -fsanitize=address,undefined)
endif()
