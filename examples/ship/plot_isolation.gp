# Draws a run of the residual bank (examples/ship/isolation.ini):
#
#   fdi run examples/ship/isolation.ini -o runs/isolation
#   gnuplot -e "run='runs/isolation'" examples/ship/plot_isolation.gp     ->  runs/isolation/plot.png
#
# One panel per residual (r_Y, r_hull, r_theta, each in units of its fault-free sigma per settling
# bin), the ground-truth fault episodes shaded (a colour per fault kind), and under each residual
# the samples at which its tests alarm. Columns are taken by name from traces.csv.
if (!exists("run")) run = 'runs/isolation'
if (!exists("out")) out = run.'/plot.png'
traces = run.'/traces.csv'

set datafile separator ','
set datafile columnheaders
stats traces using 't' nooutput
t_first = STATS_min
t_last = STATS_max

faults = "fault_engine_gain fault_shaft_speed_high fault_shaft_speed_low fault_pitch_sensor fault_pitch_leak"
colours = "#f4c2c2 #c2d4f4 #c2f4d0 #f4e6c2 #e0c2f4"
shade(flag, lo, hi) = flag > 0.5 ? hi : lo

set terminal pngcairo size 1200,1000 font ",11" noenhanced
set output out
set multiplot layout 3,1 title "Residual bank on isolation_test.ini (".run."): residuals in " \
    . "fault-free sigmas, fault episodes shaded, test alarms below each" font ",12"
set grid
set xrange [t_first:t_last]
set lmargin 10
set rmargin at screen 0.80
set key at screen 0.81, graph 1 left top vertical Left reverse samplen 2 spacing 1.1

# panel(residual, lo, hi, tests): the residual clipped to [lo, hi], the alarm rows under it.
set ylabel "r_Y"
set yrange [-40:40]
plot for [i=1:5] traces using 't':(shade(column(word(faults, i)), -40, 40)) with filledcurves \
         y1=-40 fc rgb word(colours, i) fs solid 1.0 noborder title word(faults, i)[7:], \
     traces using 't':(column('r_Y') > 30 ? 30 : column('r_Y') < -30 ? -30 : column('r_Y')) \
         with lines lw 1 lc rgb "#204080" title "r_Y (clipped to 30)", \
     traces using 't':(column('test.fuel.alarm') > 0.5 ? -36 : 1/0) with points pt 5 ps 0.3 \
         lc rgb "#c00000" title "test.fuel alarm"
set ylabel "r_hull"
set yrange [-12:12]
plot for [i=1:5] traces using 't':(shade(column(word(faults, i)), -12, 12)) with filledcurves \
         y1=-12 fc rgb word(colours, i) fs solid 1.0 noborder notitle, \
     traces using 't':'r_hull' with lines lw 1 lc rgb "#206040" title "r_hull", \
     traces using 't':(column('test.hull.alarm') > 0.5 ? -11 : 1/0) with points pt 5 ps 0.3 \
         lc rgb "#c00000" title "test.hull alarm"
set ylabel "r_theta"
set xlabel "t [s]"
set yrange [-25:25]
plot for [i=1:5] traces using 't':(shade(column(word(faults, i)), -25, 25)) with filledcurves \
         y1=-25 fc rgb word(colours, i) fs solid 1.0 noborder notitle, \
     traces using 't':(column('r_theta') > 20 ? 20 : column('r_theta') < -20 ? -20 : column('r_theta')) \
         with lines lw 1 lc rgb "#604020" title "r_theta (clipped to 20)", \
     traces using 't':(column('test.pitch_jump.alarm') > 0.5 ? -21 : 1/0) with points pt 5 \
         ps 0.3 lc rgb "#c00000" title "test.pitch_jump alarm", \
     traces using 't':(column('test.pitch_drift.alarm') > 0.5 ? -23.5 : 1/0) with points pt 5 \
         ps 0.3 lc rgb "#e07000" title "test.pitch_drift alarm"
unset multiplot
