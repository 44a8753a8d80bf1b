#!/usr/bin/env bash
# Installs this fdi build to a temporary prefix, builds examples/out_of_tree_plugin against it with
# find_package(fdi) (with GCC, and with Clang when it is there) and with the flags of its
# pkg-config file, and runs a chain that uses the plugin with the installed `fdi`.
#   out_of_tree_test.sh BUILD_DIR PLUGIN_SOURCE WORK_DIR GENERATOR
set -euo pipefail
build=$1 source=$2 work=$3 generator=${4:-Ninja}
rm -rf "$work" && mkdir -p "$work"
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
cmake -S "$source" -B "$work/build" -G "$generator" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$work/configure.log"
cmake --build "$work/build" > "$work/build.log"
# Its own test, with the helpers and the CMake function installed with fdi.
ctest --test-dir "$work/build" --output-on-failure > "$work/ctest.log" ||
  { cat "$work/ctest.log"; exit 1; }
grep -q '100% tests passed, 0 tests failed out of 2' "$work/ctest.log" ||
  { echo "the example's test did not run:"; cat "$work/ctest.log"; exit 1; } >&2
# The plugin needs the core library, not the host.
needed=$(readelf -d "$work/build/libfdi_level_alarm.so" | grep NEEDED)
grep -q 'libfdi-core\.so' <<< "$needed"
if grep -q 'libfdi\.so' <<< "$needed"; then echo "the plugin needs the host: $needed" >&2; exit 1; fi
fdi="$work/prefix/bin/fdi"
listing=$("$fdi" plugins --plugin-path "$work/build")
grep -q '| level_alarm | detector | 1.0.0 |' <<< "$listing"
# The installed fdi finds its own plugins in the install dir, and the new one on --plugin-path;
# it never looks into the build tree it came from.
grep -q "$work/prefix/lib/fdi/plugins (install dir)" <<< "$listing"
if grep -q "(build tree)" <<< "$listing"; then echo "the installed fdi searches the build tree" >&2; exit 1; fi

# Built with Clang, the same plugin loads in the host GCC built: the fingerprint holds the facts
# that decide the ABI, not the compiler's name.
if command -v clang++-14 > /dev/null; then
  cmake -S "$source" -B "$work/clang" -G "$generator" -DCMAKE_PREFIX_PATH="$work/prefix" \
    -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=Release > "$work/clang-configure.log"
  cmake --build "$work/clang" > "$work/clang-build.log"
  clang_listing=$("$fdi" plugins --plugin-path "$work/clang" 2>&1)
  grep -q '| level_alarm | detector | 1.0.0 |' <<< "$clang_listing" ||
    { echo "the plugin built with Clang is refused: $clang_listing" >&2; exit 1; }
fi

# Without CMake: the compile and link flags from the installed pkg-config file.
export PKG_CONFIG_PATH="$work/prefix/lib/pkgconfig"
mkdir -p "$work/pc"
# shellcheck disable=SC2046  # the flags are words
c++ -std=c++20 -shared -fPIC -O2 -DFDI_PLUGIN_NAME='"level_alarm"' $(pkg-config --cflags fdi) \
  "$source/level_alarm.cpp" -o "$work/pc/libfdi_level_alarm.so" $(pkg-config --libs fdi)
pc_listing=$("$fdi" plugins --plugin-path "$work/pc" 2>&1)
grep -q '| level_alarm | detector | 1.0.0 |' <<< "$pc_listing" ||
  { echo "the plugin built with pkg-config flags is refused: $pc_listing" >&2; exit 1; }
printf 't,x,fault_jump\n0,0,0\n1,0.5,0\n2,3,1\n3,3,1\n4,0,0\n' > "$work/data.csv"
cat > "$work/chain.ini" <<INI
[plant]
plugin = csv_replay
file = data.csv
[detector.level]
plugin = level_alarm
input = x
limit = 1
[test.level]
residual = x
detector = detector.level
faults = jump
INI
"$fdi" run "$work/chain.ini" --plugin-path "$work/build" -o "$work/run" > "$work/run.log"
grep -q '| jump | 2 | 4 | yes | 0 | jump |' "$work/run.log" || { cat "$work/run.log"; exit 1; }
echo "out-of-tree plugin built against the install and ran"
rm -rf "$work"
