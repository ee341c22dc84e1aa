#!/bin/sh
# Tags on the walkers scenario (docs/beacons.md, "Tags"): civnav-sim -> beacon-slam (SLAM, SLAM
# tied to three surveyed beacons, localization on the true map, the ToA baseline) -> scored by
# civnav_score_tags. Usage: bench/beacons/tags_walkers.sh [BUILD_DIR] [SEEDS...]
set -eu
B=${1:-build}; shift 2>/dev/null || true
SEEDS=${*:-1 2 3}
T=$(mktemp -d)
$B/apps/civnav-sim/civnav-sim --config config/beacons_walkers.ini --out "file://$T/w.lcmlog?mode=w" >/dev/null
# The shipped config (the simulator turns at [robot] turn_rate_rad_s, which it accepts).
cp config/beacon_slam.ini $T/sim.ini
$B/bench/beacons/civnav_score_tags --truth-map $T/w.lcmlog $T/truth_map.csv 0.1 >/dev/null
SURVEY=$(awk -F, 'NR>1 && NR<=4 {printf "%s%s %s %s", (NR>2?", ":""), $1, $2, $3}' $T/truth_map.csv)
(cat $T/sim.ini; printf '\n[survey]\nbeacons = %s\n' "$SURVEY") > $T/survey.ini
for s in $SEEDS; do
  for run in slam survey localize toa; do
    case $run in
      slam) args="--config $T/sim.ini" ;;
      survey) args="--config $T/survey.ini" ;;
      localize) args="--config $T/sim.ini --mode localize --map $T/truth_map.csv" ;;
      toa) args="--config $T/sim.ini --mode toa --map $T/truth_map.csv" ;;
    esac
    sum=$($B/apps/beacon-slam/beacon-slam $args --in "file://$T/w.lcmlog?speed=0" \
      --out "file://$T/o.lcmlog?mode=w" --results $T/$run$s --seed $s --particles 100 2>&1 | tail -1)
    echo "== seed $s $run: $(echo "$sum" | grep -o 'tag_latency_median_ms=[^,]*, tag_latency_max_ms=[^,]*')"
    $B/bench/beacons/civnav_score_tags $T/w.lcmlog $T/$run$s | grep -v '^map'
  done
done
rm -rf $T
