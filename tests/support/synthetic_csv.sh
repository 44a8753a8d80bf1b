# Sourced by the shell tests: make_csv SAMPLES FILE writes a synthetic recording, t, u a staircase
# (a new level of 0..6 every 200 samples) and y = 2u + 1 with a small deterministic ripple.
make_csv() {
  awk -v n="$1" 'BEGIN { print "t,u,y"; for (k = 0; k < n; k++) { u = int(k / 200) % 7;
    printf "%d,%d,%.6f\n", k, u, 2 * u + 1 + 0.01 * ((k * 7919) % 13 - 6) } }' > "$2"
}
