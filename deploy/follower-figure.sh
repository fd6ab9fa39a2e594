#!/usr/bin/env bash
# The demand follower before (git 8e9891f) and after issue 10, in closed loop on the simulated
# plant: a 1 Hz, 0.05 m heave sine from a host at RATE Hz (±40 % jitter). Prints the figures of
# both runs and draws docs/figures/follower_heave_<RATE>hz.png (gnuplot): z̈_d and the six leg
# forces. Not a test; docs/cueing.md shows its output.
# Usage: bash deploy/follower-figure.sh [RATE]   (default 60)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${STEWART_BUILD_DIR:-$root/build}"
rate="${1:-60}"
command -v gnuplot > /dev/null || { echo "follower-figure: gnuplot is missing (apt-get install gnuplot-nox)" >&2; exit 2; }
cmake --build "$build" --target follower_figure > /dev/null
out=$(mktemp -d /tmp/stewart-follower.XXXXXX)
"$build/tests/bench/follower_figure" --host-rate "$rate" --out "$out"
csv="$out/follower_${rate}hz.csv"
png="$root/docs/figures/follower_heave_${rate}hz.png"
gnuplot <<GP
set terminal pngcairo size 1200,800 font ",10"
set output "$png"
set datafile separator ","
set multiplot layout 2,1 title "1 Hz, 0.05 m heave sine from a ${rate} Hz host (±40 % jitter), closed loop"
set xrange [1:6]
set xlabel "t (s)"
set ylabel "reference heave acceleration z̈_d (m/s²)"
set grid
set key top right
plot "$csv" using 1:2 every ::1 with lines lw 1 lc rgb "#d62728" title "before (8e9891f)", \
     "$csv" using 1:3 every ::1 with lines lw 2 lc rgb "#1f77b4" title "after: jerk-limited", \
     4 with lines dt 2 lc rgb "black" title "limit ±4 m/s²", -4 with lines dt 2 lc rgb "black" notitle
set ylabel "leg force (N)"
plot for [i=4:9] "$csv" using 1:i every ::1 with lines lw 1 lc rgb "#d62728" title (i==4 ? "before: legs 1-6" : ""), \
     for [i=10:15] "$csv" using 1:i every ::1 with lines lw 2 lc rgb "#1f77b4" title (i==10 ? "after: legs 1-6" : "")
unset multiplot
GP
echo "drew $png"
rm -rf "$out"
