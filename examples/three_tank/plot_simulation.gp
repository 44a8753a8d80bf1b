# Plots a three_tank simulation written by `fdi simulate`:
#
#   build/framework/fdi simulate examples/three_tank/faults.ini -o runs/tanks.csv
#   gnuplot -e "csv='runs/tanks.csv'; out='runs/tanks.png'" examples/three_tank/plot_simulation.gp
#
# Four stacked panels against t: the levels (measured, true, set-points), the pump commands and
# what the pumps deliver, the pipe and outlet flows, and the ground-truth fault flags (each at
# its own height). Columns are taken by name from the CSV header, read with `head -1`, so the
# script needs a POSIX shell.
if (!exists("csv")) csv = 'runs/tanks.csv'
if (!exists("out")) out = csv[1:strlen(csv) - 4].'.png'

header = system("head -n 1 '".csv."' | tr -d '\\r' | tr ',' ' '")
if (words(header) == 0) { print "plot_simulation.gp: cannot read a header from ".csv; exit }
faults = ''
do for [i = 1:words(header)] {
  w = word(header, i)
  if (strlen(w) > 6 && w[1:6] eq 'fault_') { faults = faults.' '.w }
}

set datafile separator ','
stats csv using 't' nooutput
t_first = STATS_min
t_last = STATS_max

set terminal pngcairo size 1200,1200 font ",10" noenhanced
set output out
set key autotitle columnheader
set key outside right top vertical Left reverse width 2
set grid
set xrange [t_first:t_last]
set lmargin 10
set rmargin 28
set multiplot layout 4,1 title "three_tank: ".csv
set format x ''

set ylabel 'level [m]'
plot csv using 't':'h1_m' with lines lc rgb '#9fb8e0' title 'h1_m', \
     '' using 't':'h2_m' with lines lc rgb '#e0a8a8' title 'h2_m', \
     '' using 't':'h3_m' with lines lc rgb '#a8d8a8' title 'h3_m', \
     '' using 't':'h1' with lines lw 1.5 lc rgb '#0050b0' title 'h1 (true)', \
     '' using 't':'h2' with lines lw 1.5 lc rgb '#b00000' title 'h2 (true)', \
     '' using 't':'h3' with lines lw 1.5 lc rgb '#008000' title 'h3 (true)', \
     '' using 't':'h1_ref' with steps dt 2 lc rgb '#000000' title 'h1_ref', \
     '' using 't':'h2_ref' with steps dt 3 lc rgb '#000000' title 'h2_ref'

set ylabel 'pump flow [m^3/s]'
plot csv using 't':'q1' with lines lc rgb '#0050b0' title 'q1 (command)', \
     '' using 't':'q1_delivered' with lines lc rgb '#9fb8e0' title 'q1_delivered', \
     '' using 't':'q2' with lines lc rgb '#b00000' title 'q2 (command)', \
     '' using 't':'q2_delivered' with lines lc rgb '#e0a8a8' title 'q2_delivered'

set ylabel 'flow [m^3/s]'
plot csv using 't':'q13' with lines lw 1.5 lc rgb '#0050b0' title 'q13', \
     '' using 't':'q32' with lines lw 1.5 lc rgb '#008000' title 'q32', \
     '' using 't':'q20' with lines lw 1.5 lc rgb '#b00000' title 'q20', \
     '' using 't':'q_leak' with lines lw 1.5 lc rgb '#000000' title 'q_leak'

set format x '%g'
set xlabel 't [s]'
set ylabel 'fault flags'
set yrange [-0.1:1.2]
if (strlen(faults) == 0) {
  set label 1 'no fault flags in this file' at graph 0.5, 0.5 center
  plot 0 notitle lc rgb '#ffffff'
} else {
  plot for [i = 1:words(faults)] csv using 't':(column(word(faults, i)) * (1.05 - 0.1 * i)) \
       with steps lw 1.5 title word(faults, i)
}
unset multiplot
