#!/usr/bin/env bash
# Installs this fdi build to a temporary prefix, builds examples/out_of_tree_plugin against it with
# find_package(fdi), and runs a chain that uses the plugin with the installed `fdi`.
#   out_of_tree_test.sh BUILD_DIR PLUGIN_SOURCE WORK_DIR GENERATOR
set -euo pipefail
build=$1 source=$2 work=$3 generator=${4:-Ninja}
rm -rf "$work" && mkdir -p "$work"
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
cmake -S "$source" -B "$work/build" -G "$generator" -DCMAKE_PREFIX_PATH="$work/prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$work/configure.log"
cmake --build "$work/build" > "$work/build.log"
# The plugin needs the core library, not the host.
needed=$(readelf -d "$work/build/libfdi_level_alarm.so" | grep NEEDED)
grep -q 'libfdi-core\.so' <<< "$needed"
if grep -q 'libfdi\.so' <<< "$needed"; then echo "the plugin needs the host: $needed" >&2; exit 1; fi
fdi="$work/prefix/bin/fdi"
listing=$("$fdi" plugins --plugin-path "$work/build")
grep -q '| level_alarm | detector | 1.0.0 |' <<< "$listing"
# The installed fdi finds its own plugins in the install dir, and the new one on --plugin-path.
grep -q "$work/prefix/lib/fdi/plugins (install dir)" <<< "$listing"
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
