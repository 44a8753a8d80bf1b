# gnuplot -e "run='runs/demo'" examples/synthetic/plot.gp   ->  runs/demo/plot.png
# Top: measured y and the model's estimate. Middle: the windowed residual, its limits, the
# alarms. Bottom: the ground-truth fault flag.
if (!exists("run")) run = 'runs/demo'
set terminal pngcairo size 1200,900 font ",10" noenhanced
set output run.'/plot.png'
set datafile separator ','
set key autotitle columnheader
set multiplot layout 3,1 title "fdi: synthetic chain (linear model, windowed residual, limits, CUSUM)"
set xlabel 't [s]'
set ylabel 'y'
plot run.'/traces.csv' using 't':'y_m' with lines lc rgb '#999999' title 'y_m (measured)', \
     '' using 't':'y_hat' with lines lc rgb '#0060c0' title 'y_hat (linear model)'
set ylabel 'residual'
plot run.'/traces.csv' using 't':'r_y' with lines lc rgb '#0060c0' title 'r_y (mean of 10)', \
     '' using 't':'threshold.y.lo' with lines dt 2 lc rgb '#c00000' title 'limits', \
     '' using 't':'threshold.y.hi' with lines dt 2 lc rgb '#c00000' notitle, \
     '' using 't':(column('test.limits.alarm') * 0.25) with steps lc rgb '#e08000' title 'limits alarm (0.25)', \
     '' using 't':(column('test.cusum.alarm') * 0.2) with steps lc rgb '#008000' title 'CUSUM alarm (0.2)'
set ylabel 'fault'
set yrange [-0.1:1.1]
plot run.'/traces.csv' using 't':'fault_bias' with steps lc rgb '#000000' title 'fault_bias (ground truth)'
unset multiplot
