# Draws a run of the three-tank residual bank (examples/three_tank/bank.ini):
#
#   fdi run examples/three_tank/bank.ini -o runs/three_tank
#   gnuplot -e "run='runs/three_tank'" examples/three_tank/plot_bank.gp   ->  runs/three_tank/plot.png
#
# One panel per residual (r1, r2, r3, each in units of its fault-free sigma per settling bin,
# clipped to +-30), the ground-truth fault episodes shaded (a colour per fault kind, its name
# written above), and under each residual the samples at which its test alarms. Columns are
# taken by name from traces.csv.
if (!exists("run")) run = 'runs/three_tank'
if (!exists("out")) out = run.'/plot.png'
traces = run.'/traces.csv'

set datafile separator ','
set datafile columnheaders
stats traces using 't' nooutput
t_first = STATS_min
t_last = STATS_max

faults = "leak1 leak2 leak3 clog13 clog32 clog20 pump1 pump2 sensor1 sensor2 sensor3"
colours = "#f4c2c2 #c2d4f4 #c2f4d0 #f4e6c2 #e0c2f4 #c2f0f4 #f4d2b0 #d8e8b0 #e8c8d8 #c8c8e8 #e0e0a0"
shade(flag, lo, hi) = flag > 0.5 ? hi : lo
clip(x) = x > 30 ? 30 : x < -30 ? -30 : x

set terminal pngcairo size 1400,1000 font ",11" noenhanced
set output out
set multiplot layout 3,1 title "Three-tank bank on bank_test.ini (".run."): residuals in " \
    . "fault-free sigmas, fault episodes shaded, test alarms below each" font ",12"
set grid
set xrange [t_first:t_last]
set yrange [-36:36]
set lmargin 10
set rmargin at screen 0.86
set key at screen 0.87, graph 1 left top vertical Left reverse samplen 2 spacing 1.1

do for [p = 1:3] {
  r = 'r'.p
  if (p == 3) { set xlabel "t [s]" }
  set ylabel r
  plot for [i=1:11] traces using 't':(shade(column('fault_'.word(faults, i)), -36, 36)) \
           with filledcurves y1=-36 fc rgb word(colours, i) fs solid 1.0 noborder \
           title (p == 1 ? word(faults, i) : ''), \
       traces using 't':(clip(column(r))) with lines lw 1 lc rgb "#204080" title r, \
       traces using 't':(column('test.t'.p.'.alarm') > 0.5 ? -33 : 1/0) with points pt 5 \
           ps 0.3 lc rgb "#c00000" title 'test.t'.p.' alarm'
}
unset multiplot
