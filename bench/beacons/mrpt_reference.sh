#!/bin/bash
# The MRPT reference of beacon-slam: MRPT's own rbpf-slam (package mrpt-apps) on a rawlog, over
# seeds, its final beacon map scored against ground truth.
#
#   bench/beacons/mrpt_reference.sh [--rawlog FILE] [--truth FILE | --truth-log LOG] [--ini FILE]
#                                   [--seeds "1 2 .."] [--fit none|se2] [--build DIR] [--keep DIR]
#
# Defaults: MRPT's RO-SLAM demo (/usr/share/mrpt/datasets/RO-SLAM_demo.rawlog, its
# RO-SLAM_demo_ground_truth.txt) with /usr/share/mrpt/config_files/rbpf-slam/
# RO-SLAM_simulatedData_MC.ini, seeds 1..10, no fit. For each seed a copy of the ini is written
# into a temporary folder (never into the repository) with RANDOM_SEED=<seed>, LOG_FREQUENCY=0,
# SAVE_MAP_IMAGES=0, SAVE_3D_SCENE=0, SHOW_PROGRESS_IN_WINDOW=0 and logOutput_dir in that folder;
# `rbpf-slam INI RAWLOG` runs, and its final map (finalMap_..._CBeaconMap_00_covs.txt: id x y z
# and covariance) is scored by civnav-eval, as beacon-slam's maps are: written as a beacons.csv
# (`id,x,y,sxx,sxy,syy`) and given with `--beacons` against the GT_BEACONS of a truth log, by beacon
# id. The truth log is `civnav-import rawlog RAWLOG --ground-truth TRUTH` (MRPT's `id x y z ...`
# ground-truth files), or given with --truth-log (e.g. `civnav-import plaza FOLDER` for Plaza's
# survey). --fit se2 reports the errors after civnav-eval's rigid SE(2) fit (for a map built in
# another frame, such as a rawlog that starts at (0, 0, 0)), none those in the truth frame. Errors
# are planar distances (the demo's beacons and estimates all have z = 0).
#
# Prints one row per seed (max and median beacon error in mm, beacons found of those in the
# truth, MRPT's own "total time" in s: the wall-clock time of its mapping loop, and the CPU time,
# user + system, of the whole rbpf-slam process) and the medians over seeds. Exit status 2 when rbpf-slam or
# an input is missing, 1 when a run fails.
set -euo pipefail

rawlog=/usr/share/mrpt/datasets/RO-SLAM_demo.rawlog
truth=/usr/share/mrpt/datasets/RO-SLAM_demo_ground_truth.txt
truth_log=""
build="$(cd "$(dirname "$0")/../.." && pwd)/build"
ini=/usr/share/mrpt/config_files/rbpf-slam/RO-SLAM_simulatedData_MC.ini
seeds="1 2 3 4 5 6 7 8 9 10"
fit=none
keep=""
while [ $# -gt 0 ]; do
  case "$1" in
    --rawlog) rawlog="$2"; shift 2 ;;
    --truth) truth="$2"; shift 2 ;;
    --truth-log) truth_log="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --ini) ini="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --fit) fit="$2"; shift 2 ;;
    --keep) keep="$2"; shift 2 ;;
    -h|--help) sed -n '2,27p' "$0"; exit 0 ;;
    *) echo "mrpt_reference.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
command -v rbpf-slam >/dev/null || { echo "mrpt_reference.sh: rbpf-slam not found (package mrpt-apps)" >&2; exit 2; }
for exe in civnav-import/civnav-import civnav-eval/civnav-eval; do
  [ -x "$build/apps/$exe" ] || { echo "mrpt_reference.sh: $build/apps/$exe not built" >&2; exit 2; }
done
for f in "$rawlog" "${truth_log:-$truth}" "$ini"; do
  [ -r "$f" ] || { echo "mrpt_reference.sh: cannot read '$f'" >&2; exit 2; }
done
case "$fit" in none|se2) ;; *) echo "mrpt_reference.sh: --fit none|se2" >&2; exit 2 ;; esac

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# set_key FILE KEY VALUE: replaces KEY's value in [MappingApplication] (or adds it there); MRPT's
# ini files have CRLF line ends, written back as LF.
set_key() {
  awk -v key="$2" -v val="$3" '
    BEGIN { done = 0 }
    { sub(/\r$/, "") }
    /^\[/ { if (insec && !done) { print key "=" val; done = 1 } insec = ($0 == "[MappingApplication]") }
    {
      if (insec && !done) {
        line = $0; sub(/^[ \t]+/, "", line)
        if (index(line, key) == 1) {
          rest = substr(line, length(key) + 1); sub(/^[ \t]+/, "", rest)
          if (substr(rest, 1, 1) == "=") { print key "=" val; done = 1; next }
        }
      }
      print
    }
    END { if (insec && !done) print key "=" val }' "$1" > "$1.tmp" && mv "$1.tmp" "$1"
}

# The truth as a log with GT_BEACONS.
if [ -z "$truth_log" ]; then
  truth_log="$work/truth.lcmlog"
  "$build/apps/civnav-import/civnav-import" rawlog "$rawlog" --ground-truth "$truth" \
    --out "$truth_log" > "$work/import.txt"
fi

# score MAP DIR: "max_mm median_mm found total" from civnav-eval's beacon_summary.csv.
score() {
  awk 'BEGIN { print "id,x,y,sxx,sxy,syy" }
       /^[ \t]*(#|%|$)/ { next }
       { printf "%s,%s,%s,%s,%s,%s\n", $1, $2, $3, $5, $10, $6 }  # MRPT: id x y z C00 C11 C22 D2 D3 C01 C12 C12' "$1" > "$2/mrpt_beacons.csv"
  "$build/apps/civnav-eval/civnav-eval" --truth "$truth_log" --run "$truth_log" \
    --results "$2/eval" --beacons "$2/mrpt_beacons.csv" > "$2/eval.txt"
  local frame=truth
  [ "$fit" = se2 ] && frame='SE(2)'
  awk -F, -v frame="$frame" '
    NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next }
    $h["estimate"] == "beacons.csv" && $h["frame"] == frame {
      printf "%.1f %.1f %d %d\n", 1000 * $h["max_m"], 1000 * $h["median_m"], $h["beacons"], $h["truth_beacons"] }' \
    "$2/eval/beacon_summary.csv"
}

median() { sort -g | awk '{ v[NR] = $1 } END { if (NR == 0) { print "nan"; exit } print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

echo "# rbpf-slam $(basename "$ini") on $(basename "$rawlog"), truth $(basename "$truth_log") (GT_BEACONS), fit $fit; scored by civnav-eval"
printf "%-5s %10s %13s %8s %14s %10s\n" seed max_mm median_mm beacons total_time_s cpu_s
: > "$work/rows"
for seed in $seeds; do
  dir="$work/seed$seed"
  mkdir -p "$dir"
  cp "$ini" "$dir/run.ini"
  set_key "$dir/run.ini" RANDOM_SEED "$seed"
  set_key "$dir/run.ini" LOG_FREQUENCY 0
  set_key "$dir/run.ini" SAVE_MAP_IMAGES 0
  set_key "$dir/run.ini" SAVE_3D_SCENE 0
  set_key "$dir/run.ini" SHOW_PROGRESS_IN_WINDOW 0
  set_key "$dir/run.ini" logOutput_dir "$dir/out"
  TIMEFORMAT='%U %S'
  if ! { time (cd "$dir" && rbpf-slam run.ini "$rawlog" > "$dir/rbpf.log" 2>&1); } 2> "$dir/cpu"; then
    echo "mrpt_reference.sh: rbpf-slam failed for seed $seed; its log:" >&2
    tail -20 "$dir/rbpf.log" >&2
    exit 1
  fi
  map=$(ls "$dir"/out/finalMap_*CBeaconMap_00_covs.txt 2>/dev/null | head -1 || true)
  [ -n "$map" ] || { echo "mrpt_reference.sh: no beacon map written for seed $seed" >&2; exit 1; }
  t=$(sed -n 's/.*total time: \([0-9.]*\) sec.*/\1/p' "$dir/rbpf.log" | tail -1)
  cpu=$(awk '{ printf "%.3f", $1 + $2 }' "$dir/cpu")
  read -r emax emed found total <<< "$(score "$map" "$dir")"
  printf "%-5s %10s %13s %8s %14s %10s\n" "$seed" "$emax" "$emed" "$found/$total" "${t:-nan}" "$cpu"
  echo "$emax $emed $found $total ${t:-nan} $cpu" >> "$work/rows"
  if [ -n "$keep" ]; then mkdir -p "$keep"; cp -r "$dir" "$keep/"; fi
done
printf "%-5s %10s %13s %8s %14s %10s\n" median \
  "$(cut -d' ' -f1 "$work/rows" | median)" "$(cut -d' ' -f2 "$work/rows" | median)" \
  "$(cut -d' ' -f3 "$work/rows" | median)/$(head -1 "$work/rows" | cut -d' ' -f4)" \
  "$(cut -d' ' -f5 "$work/rows" | median)" "$(cut -d' ' -f6 "$work/rows" | median)"
