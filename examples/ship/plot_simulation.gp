# Plots a ship_propulsion simulation written by `fdi simulate`:
#
#   build/framework/fdi simulate examples/ship/simulate_test.ini -o runs/ship_test.csv
#   gnuplot -e "csv='runs/ship_test.csv'; out='runs/ship_test.png'" examples/ship/plot_simulation.gp
#
# Five stacked panels against t: pitch (lever, theta_ref, theta_m, theta), shaft speed (n_m,
# n_ref, n), ship speed (U_m, U), fuel index (Y_m, Y), and the ground-truth fault flags. Columns
# are taken by name from the CSV header. `lever` is drawn only when the file has it (combinator
# mode), and the last panel draws every `fault_<name>` column the file has (for
# examples/ship/paper_test.ini: fault_shaft_speed_high and fault_engine_gain), each flag at its
# own height (1, 0.9, 0.8, ...), so overlapping episodes stay apart. The header is read with
# `head -1`, so the script needs a POSIX shell.
if (!exists("csv")) csv = 'runs/ship_test.csv'
if (!exists("out")) out = csv[1:strlen(csv) - 4].'.png'

header = system("head -n 1 '".csv."' | tr -d '\\r' | tr ',' ' '")
if (words(header) == 0) { print "plot_simulation.gp: cannot read a header from ".csv; exit }
has(name) = strstrt(' '.header.' ', ' '.name.' ') > 0
faults = ''
do for [i = 1:words(header)] {
  w = word(header, i)
  if (strlen(w) > 6 && w[1:6] eq 'fault_') { faults = faults.' '.w }
}

set datafile separator ','
stats csv using 't' nooutput
t_first = STATS_min
t_last = STATS_max

set terminal pngcairo size 1200,1500 font ",10" noenhanced
set output out
set key autotitle columnheader
set key outside right top vertical Left reverse width 2
set grid
set xrange [t_first:t_last]
set lmargin 10
set rmargin 28
set multiplot layout 5,1 title "ship_propulsion: ".csv
set format x ''

if (has('lever')) {
  set ylabel 'pitch [P/D], lever'
  plot csv using 't':'theta_m' with lines lc rgb '#b0b0b0' title 'theta_m (measured)', \
       '' using 't':'theta' with lines lw 1.5 lc rgb '#0060c0' title 'theta (true)', \
       '' using 't':'theta_ref' with lines dt 2 lw 1.5 lc rgb '#c00000' title 'theta_ref', \
       '' using 't':'lever' with steps lw 1.5 lc rgb '#000000' title 'lever'
} else {
  set ylabel 'pitch [P/D]'
  plot csv using 't':'theta_m' with lines lc rgb '#b0b0b0' title 'theta_m (measured)', \
       '' using 't':'theta' with lines lw 1.5 lc rgb '#0060c0' title 'theta (true)', \
       '' using 't':'theta_ref' with lines dt 2 lw 1.5 lc rgb '#c00000' title 'theta_ref'
}

set ylabel 'shaft speed [rev/s]'
plot csv using 't':'n_m' with lines lc rgb '#b0b0b0' title 'n_m (measured)', \
     '' using 't':'n' with lines lw 1.5 lc rgb '#0060c0' title 'n (true)', \
     '' using 't':'n_ref' with lines dt 2 lw 1.5 lc rgb '#c00000' title 'n_ref'

set ylabel 'ship speed [m/s]'
plot csv using 't':'U_m' with lines lc rgb '#b0b0b0' title 'U_m (measured)', \
     '' using 't':'U' with lines lw 1.5 lc rgb '#0060c0' title 'U (true)'

set ylabel 'fuel index Y'
plot csv using 't':'Y_m' with lines lc rgb '#b0b0b0' title 'Y_m (measured)', \
     '' using 't':'Y' with lines lw 1.5 lc rgb '#0060c0' title 'Y (true)'

set ylabel 'fault flags'
set format x '%g'
set xlabel 't [s]'
set yrange [-0.1:1.15]
if (words(faults) > 0) {
  plot for [i = 1:words(faults)] csv using 't':(column(word(faults, i)) * (1.1 - 0.1 * i)) \
       with steps lw 2 lc i title word(faults, i)
} else {
  set label 1 'no fault_ columns in this file' at graph 0.5, 0.5 center
  plot 0 with lines lc rgb '#b0b0b0' notitle
}
unset multiplot
