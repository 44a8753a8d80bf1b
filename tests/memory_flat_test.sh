#!/usr/bin/env bash
# Replays a short and a long CSV through a chain of the first plugins and checks that the peak
# memory of `fdi run` does not grow with the length of the recording (streamed in and out).
#   memory_flat_test.sh FDI PEAK_RSS WORKDIR LONG_SAMPLES
set -euo pipefail
fdi=$1 peak=$2 work=$3 long=${4:-2000000}
short=100000
rm -rf "$work" && mkdir -p "$work"
. "$(dirname "$0")/support/synthetic_csv.sh"
make_csv 5000 "$work/train.csv"
make_csv $short "$work/short.csv"
make_csv "$long" "$work/long.csv"
for n in short long; do
  cat > "$work/$n.ini" <<INI
[plant]
plugin = csv_replay
file = $n.csv
[data.train]
plugin = csv_replay
file = train.csv
[train]
data = data.train
[model.y]
plugin = linear
inputs = u u[-25]
target = y
file = model.json
[residual.y]
plugin = difference
measured = y
estimate = y_hat
output = r
window = 50
[threshold.y]
plugin = fixed_threshold
k = 5
residual = r
[detector.c]
plugin = two_sided_cusum
input = r
drift = 1
threshold = 10
scale = sigma
restart = true
[test.limits]
residual = r
threshold = threshold.y
[test.cusum]
residual = r
detector = detector.c
INI
done
"$fdi" train "$work/short.ini" > /dev/null
kib() { "$peak" "$fdi" run "$work/$1.ini" -o "$work/run_$1" 2>&1 >/dev/null | awk '/peak_rss_kib/ { print $2 }'; }
a=$(kib short)
b=$(kib long)
rows=$(($(wc -l < "$work/run_long/traces.csv") - 1))
echo "peak RSS: $short samples $a KiB, $long samples $b KiB; traces rows $rows"
[ "$rows" -eq "$long" ] || { echo "FAIL: the long run wrote $rows rows, not $long"; exit 1; }
# Flat: the long run may use at most 10 % (and 4 MiB) more than the short one.
if [ "$b" -gt $((a + a / 10 + 4096)) ]; then
  echo "FAIL: peak memory grew with the replay length"; exit 1
fi
rm -rf "$work"
echo "memory is flat"
