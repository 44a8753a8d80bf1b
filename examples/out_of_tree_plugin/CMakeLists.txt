# An fdi plugin built outside the fdi tree, against an installed fdi:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/where/fdi/is/installed && cmake --build build
#   ctest --test-dir build            # its test, with GoogleTest (libgtest-dev)
#   fdi plugins --plugin-path build
cmake_minimum_required(VERSION 3.25)
project(fdi_level_alarm LANGUAGES CXX)

find_package(fdi 0.1 REQUIRED)
enable_testing()
fdi_add_plugin(level_alarm SOURCES level_alarm.cpp)
fdi_add_plugin_test(level_alarm SOURCES level_alarm_test.cpp)
