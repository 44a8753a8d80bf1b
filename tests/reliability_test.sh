#!/usr/bin/env bash
# What a user's machine must never see, tried with the built `fdi`, one class of defect per call:
#   reliability_test.sh CLASS FDI WORKDIR [PLUGIN_DIR]
#   user_data    model files, run folders and simulate outputs never land on what fdi did not write
#   interrupted  SIGINT/SIGTERM leave nothing behind and exit 130/143; a SIGKILL's leftovers go
#                at the next write there
#   plugins      a damaged plugin library is reported by name, the others still load
#   unbounded    endless and oversized inputs are refused with the limit named
#   consistency  bench merge refuses shards whose inputs differ
#   errors       errors name file and line, and a bad input file exits 2
set -euo pipefail
class=$1 fdi=$2 work=$3 plugin_dir=${4:-}
. "$(dirname "$0")/support/synthetic_csv.sh"
rm -rf "$work" && mkdir -p "$work" && cd "$work"

fail() { echo "FAIL: $*" >&2; exit 1; }
# Runs fdi, keeps its status in $status and its output (both streams) in $out.
run() { set +e; out=$("$fdi" "$@" 2>&1); status=$?; set -e; }
expect() {  # STATUS TEXT: the last run exited STATUS and said TEXT
  [ "$status" -eq "$1" ] || fail "exit $status, not $1: fdi ${last:-} said: $out"
  [ -z "${2:-}" ] || grep -qF -- "$2" <<<"$out" || fail "no '$2' in: $out"
}
digest() { find "$@" -type f -print0 | sort -z | xargs -0 sha256sum; }
leftovers() { find "${1:-.}" -name '*.fdi-partial.*' -o -name '*.fdi-tmp.*' -o -name '*.fdi-old.*'; }

chain() {  # FILE DATA MODEL_FILE: a trained linear chain replaying DATA
  cat > "$1" <<INI
[plant]
plugin = csv_replay
file = $2
[data.train]
plugin = csv_replay
file = train.csv
[train]
data = data.train
[model.y]
plugin = linear
inputs = u u[-1]
target = y
file = $3
[residual.y]
plugin = difference
measured = y
estimate = y_hat
output = r
[threshold.y]
plugin = fixed_threshold
k = 5
residual = r
[test.limits]
residual = r
threshold = threshold.y
INI
}
make_csv 3000 train.csv

user_data() {
  mkdir mine && cp train.csv mine/data.csv && echo "my notes" > mine/notes.txt
  chain mine/chain.ini data.csv model.json
  chain mine/self.ini data.csv self.ini
  chain mine/data_model.ini data.csv data.csv
  chain mine/notes_model.ini data.csv notes.txt
  cp train.csv mine/train.csv
  { cat mine/chain.ini; printf '[model.z]\nplugin = linear\ninputs = u\ntarget = y\noutput = z_hat\nfile = model.json\n'; } > mine/twice.ini
  local before; before=$(digest mine)
  last="train self.ini"; run train mine/self.ini
  expect 2 "is the chain's config, which the chain reads: fdi never writes over an input"
  last="train data_model.ini"; run train mine/data_model.ini; expect 2 "[plant] file"
  last="train notes_model.ini"; run train mine/notes_model.ini; expect 2 "is not an fdi model file"
  last="train twice.ini"; run train mine/twice.ini; expect 2 "is also the file of [model.y]"
  [ "$(digest mine)" = "$before" ] || fail "a refused training changed the user's files"
  [ -z "$(leftovers mine)" ] || fail "a refused training left $(leftovers mine)"

  last="train chain.ini"; run train mine/chain.ini; expect 0
  last="train chain.ini again"; run train mine/chain.ini; expect 0  # over its own model file
  before=$(digest mine)
  # --force replaces only what fdi wrote.
  last="run -o mine --force"; run run mine/chain.ini -o mine --force
  expect 2 "fdi never replaces a folder that holds an input"
  mkdir theirs && echo keep > theirs/keep.txt
  last="run -o theirs --force"; run run mine/chain.ini -o theirs --force
  expect 2 "--force does not replace it"
  [ "$(cat theirs/keep.txt)" = keep ] || fail "--force replaced a folder fdi did not write"
  last="run -o runs/a"; run run mine/chain.ini -o runs/a; expect 0
  last="run -o runs/a again"; run run mine/chain.ini -o runs/a; expect 2 "exists already"
  last="run -o runs/a --force"; run run mine/chain.ini -o runs/a --force; expect 0
  # A run folder that holds an input of the chain is not replaced.
  cp mine/chain.ini runs/a/chain.ini && cp mine/data.csv mine/train.csv mine/model.json runs/a/
  last="run runs/a/chain.ini -o runs/a --force"; run run runs/a/chain.ini -o runs/a --force
  expect 2 "which the chain reads: fdi never replaces a folder that holds an input"
  [ -f runs/a/data.csv ] || fail "a run replaced the folder holding its own data"
  # simulate: never over an input, and --force only over what simulate wrote.
  last="simulate -o chain.ini"; run simulate mine/chain.ini -o mine/chain.ini --force
  expect 2 "which the chain reads"
  last="simulate -o notes.txt"; run simulate mine/chain.ini -o mine/notes.txt --force
  expect 2 "--force does not replace it"
  last="simulate -o out.csv"; run simulate mine/chain.ini -o out.csv; expect 0
  last="simulate -o out.csv --force"; run simulate mine/chain.ini -o out.csv --force; expect 0
  [ "$(digest mine)" = "$before" ] || fail "a refused command changed the user's files"
  [ -z "$(leftovers .)" ] || fail "left: $(leftovers .)"
  # A file the disk cannot hold is not begun: 1e11 samples of the ship.
  printf '[plant]\nplugin = ship_propulsion\nscenario = big.ini\n[scenario]\nduration = 1e11\n' > big.ini
  printf 'sample_period = 1.0\nseed = 1\nmode = combinator\ninitial_lever = 0.7\n' >> big.ini
  # (At most 100 MB in any case, should the check fail: ulimit -f.)
  last="simulate 1e11 samples"; set +e; out=$(ulimit -f 100000; "$fdi" simulate big.ini -o big.csv 2>&1)
  status=$?; set -e
  expect 1 "Not enough free space for 'big.csv': the other 99999999000 samples of"
  [ ! -e big.csv ] && [ -z "$(leftovers .)" ] || fail "a refused simulate left a file"
}

# Starts `fdi ARGS...` in the background, waits until it has begun writing (a temporary name
# appears under WATCH), sends SIGNAL and checks the exit status and that nothing is left.
interrupt() {  # SIGNAL STATUS WATCH ARGS...
  local signal=$1 want=$2 watch=$3; shift 3
  "$fdi" "$@" > out.log 2>&1 &
  local pid=$!
  for _ in $(seq 1 600); do
    [ -n "$(leftovers "$watch")" ] && break
    kill -0 $pid 2>/dev/null || break
    sleep 0.05
  done
  [ -n "$(leftovers "$watch")" ] || fail "fdi $* wrote no temporary to interrupt: $(cat out.log)"
  kill -"$signal" $pid
  set +e; wait $pid; status=$?; set -e
  out=$(cat out.log)
  if [ "$signal" = KILL ]; then return; fi
  last="$* ($signal)"; expect "$want" "stopped by SIG$signal"
  [ -z "$(leftovers "$watch")" ] || fail "SIG$signal left $(leftovers "$watch")"
  [ -z "$(leftovers "${TMPDIR:-/tmp}" | grep "\.$pid\$" || true)" ] ||
    fail "SIG$signal left a scratch folder in ${TMPDIR:-/tmp}"
}

interrupted() {
  make_csv 1500000 long.csv
  chain long.ini long.csv model.json
  last=train; run train long.ini; expect 0
  mkdir out
  interrupt INT 130 out run long.ini -o out/run
  [ ! -e out/run ] || fail "an interrupted run left its run folder"
  interrupt TERM 143 out run long.ini -o out/run
  interrupt TERM 143 out simulate long.ini -o out/plant.csv
  [ ! -e out/plant.csv ] || fail "an interrupted simulate left its output"
  interrupt INT 130 out bench long.ini --seeds 1-20 -j 2 -o out/bench
  [ ! -e out/bench ] || fail "an interrupted bench left its folder"
  # A SIGKILL cannot be caught: the next command that writes there removes what it left.
  interrupt KILL 137 out run long.ini -o out/run
  [ -n "$(leftovers out)" ] || fail "SIGKILL left nothing to clean: the test proves nothing"
  mkdir out/sim
  interrupt KILL 137 out/sim simulate long.ini -o out/sim/plant.csv
  [ -n "$(leftovers out/sim)" ] || fail "SIGKILL left nothing to clean: the test proves nothing"
  make_csv 500 short.csv
  chain short.ini short.csv model.json
  last="run after KILL"; run run short.ini -o out/next
  expect 0 "removed 'out/run.fdi-partial."
  last="simulate after KILL"; run simulate short.ini -o out/sim/plant.csv
  expect 0 "removed 'out/sim/plant.csv.fdi-partial."
  [ -z "$(leftovers out)" ] || fail "the leftovers of SIGKILL stayed: $(leftovers out)"
  # A reader that goes away ends the output to it, not the command.
  set +e; "$fdi" run short.ini -o out/piped 2>/dev/null | true; status=${PIPESTATUS[0]}; set -e
  [ "$status" -eq 0 ] || fail "fdi run into a closed pipe exited $status"
  [ -f out/piped/summary.json ] || fail "fdi run into a closed pipe did not write its run folder"
  [ -z "$(leftovers out)" ] || fail "fdi run into a closed pipe left $(leftovers out)"
}

plugins() {
  [ -n "$plugin_dir" ] || fail "plugins needs the build's plugin folder"
  mkdir lib && cp "$plugin_dir"/libfdi_*.so lib/
  local size; size=$(stat -c %s lib/libfdi_linear.so)
  truncate -s $((size / 2)) lib/libfdi_linear.so
  last="plugins"; run plugins --plugin-path lib
  [ "$status" -lt 128 ] || fail "fdi plugins died of signal $((status - 128))"
  grep -qF "libfdi_linear.so" <<<"$out" || fail "the damaged library is not named: $out"
  grep -q "| difference |" <<<"$out" || fail "the other plugins are not listed: $out"
  chain c.ini train.csv model.json
  last="check with the damaged plugin"; run check c.ini --plugin-path lib
  expect 2 "libfdi_linear.so"
}

unbounded() {
  last="check /dev/zero"; run check /dev/zero; expect 2 "/dev/zero"
  mkfifo endless.ini
  timeout 60 sh -c 'yes "# a comment that never ends" > endless.ini' 2>/dev/null &
  last="check FIFO"; run check endless.ini; expect 2 "endless.ini"
  wait || true
  head -c 3000000 /dev/zero | tr '\0' 'x' > wide.csv
  chain wide.ini wide.csv model.json
  last="check a 3 MB line"; run check wide.ini; expect 2 "wide.csv:1"
}

consistency() {
  make_csv 2000 data.csv
  chain c.ini data.csv model.json
  last=train; run train c.ini; expect 0
  last="shard 1"; run bench c.ini --seeds 1-2 --shard 1/2 -o s1.json; expect 0
  sed -i '5s/.*/3,0,1.5/' data.csv  # the data changes between the shards
  last="shard 2"; run bench c.ini --seeds 1-2 --shard 2/2 -o s2.json; expect 0
  last="merge"; run bench merge s1.json s2.json -o merged; expect 2 "digest"
  [ ! -e merged ] || fail "shards of different inputs were merged"
}

errors() {
  chain c.ini train.csv model.json
  sed -i 's/^estimate = y_hat/estimate = nope/' c.ini
  last="check missing channel"; run check c.ini
  expect 2 "c.ini:17: [residual.y] (plugin difference) reads channel 'nope'"
  chain d.ini bad.csv model.json
  { head -n 1000 train.csv; echo "999,nan,1"; } > bad.csv
  last=train; run train d.ini; expect 0
  last="--seed -1"; run simulate d.ini --seed -1 -o wrapped.csv; expect 2 "'-1' is not a seed"
  [ ! -e wrapped.csv ] || fail "a negative seed was taken"
  last="run on a bad CSV"; run run d.ini -o bad_run; expect 2 "bad.csv:1001"
  [ ! -e bad_run ] || fail "a failed run left its folder"
}

"$class"
echo "$class: ok"
