#!/bin/bash
# Localization-only mode and the ToA baseline on CMU Plaza 1 (docs/beacons.md). The "saved map" is
# the log's GT_BEACONS (the data set's survey, *_TL.txt) written to a beacons.csv with 0.1 m sigma:
# for this evaluation ONLY; beacon-slam reads it from the file, never from a GT_* channel.
# Scored by civnav-eval (path.tum against GT_POSE, truth poses matched within 0.1 s; the ToA path
# also within 1 s, its fixes being one per ranging epoch).
# Usage: bench/beacons/plaza_localize.sh [BUILD_DIR] [PLAZA_FOLDER] [PARTICLES] [SEEDS...]
set -eu
B=${1:-build}; P=${2:-../shared/data/plaza1}; N=${3:-100}
shift 3 2>/dev/null || shift $#
SEEDS=${*:-1 2 3}
T=$(mktemp -d)
score() {  # RESULTS_DIR [TOLERANCE_S]
  $B/apps/civnav-eval/civnav-eval --truth $T/p1.lcmlog --run $T/o.lcmlog --results $1/eval \
    --path $1/path.tum --time-tolerance ${2:-0.1} | grep -o 'path path.tum.*%'
}
$B/apps/civnav-import/civnav-import plaza $P --out $T/p1.lcmlog >/dev/null
$B/bench/beacons/civnav_score_tags --truth-map $T/p1.lcmlog $T/map.csv 0.1
for s in $SEEDS; do
  sum=$($B/apps/beacon-slam/beacon-slam --config config/beacons_localize.ini --map $T/map.csv \
    --in "file://$T/p1.lcmlog?speed=0" --out "file://$T/o.lcmlog?mode=w" --results $T/loc$s \
    --seed $s --particles $N 2>&1 | tail -1)
  echo "== localize seed $s, $N particles: $(echo "$sum" | grep -o 'range_scale=.*')"
  score $T/loc$s
done
sum=$($B/apps/beacon-slam/beacon-slam --config config/beacons_toa.ini --map $T/map.csv \
  --in "file://$T/p1.lcmlog?speed=0" --out "file://$T/o.lcmlog?mode=w" --results $T/toa 2>&1 | tail -1)
echo "== toa: $(echo "$sum" | grep -o 'toa_fixes=[^,]*, toa_failed=[^,]*')"
score $T/toa
echo "(within 1 s)"; score $T/toa 1
rm -rf $T
