#!/bin/bash
# beacon-slam over seeds, scored by civnav-eval: the one way the figures of docs/beacons.md are made.
#
#   bench/beacons/plaza_runs.sh [--data FOLDER | --scenario INI] [--degrade-odometry SEED]
#                               [--seeds "1 2 3 4 5"] [--particles N] [--config INI]
#                               [--build DIR] [--keep DIR]
#
# Input: a CMU range-only data set folder (default ../shared/data/plaza1 beside the repository)
# through `civnav-import plaza FOLDER [--degrade-odometry SEED]`, or a civnav-sim beacons scenario
# (`civnav-sim --config INI`). For each seed: `beacon-slam --config INI --seed S [--particles N]
# --results DIR` (default config/beacon_slam.ini, as shipped) and `civnav-eval --truth LOG --run
# SLAM.lcmlog --beacons DIR/beacons.csv --path DIR/path.tum` (truth from the log's GT_* channels).
# Prints one row per seed from civnav-eval's beacon_summary.csv / path_summary.csv (beacons.csv
# and path.tum) and beacon-slam's filter_cpu_s, then the median and the worst over the seeds.
# Everything is written into a temporary folder (--keep DIR: into DIR, kept).
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
data="$here/../shared/data/plaza1"
scenario=""
degrade=""
seeds="1 2 3 4 5"
particles=""
config="$here/config/beacon_slam.ini"
build="$here/build"
keep=""
while [ $# -gt 0 ]; do
  case "$1" in
    --data) data="$2"; shift 2 ;;
    --scenario) scenario="$2"; shift 2 ;;
    --degrade-odometry) degrade="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --particles) particles="$2"; shift 2 ;;
    --config) config="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --keep) keep="$2"; shift 2 ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    *) echo "plaza_runs.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
for exe in civnav-import/civnav-import civnav-sim/civnav-sim beacon-slam/beacon-slam civnav-eval/civnav-eval; do
  [ -x "$build/apps/$exe" ] || { echo "plaza_runs.sh: $build/apps/$exe not built" >&2; exit 2; }
done
if [ -n "$keep" ]; then work="$keep"; mkdir -p "$work"; else work=$(mktemp -d); trap 'rm -rf "$work"' EXIT; fi

log="$work/input.lcmlog"
if [ -n "$scenario" ]; then
  "$build/apps/civnav-sim/civnav-sim" --config "$scenario" --out "file://$log?mode=w" > "$work/input.txt"
  echo "input: civnav-sim --config $scenario"
else
  [ -d "$data" ] || { echo "plaza_runs.sh: no data folder '$data'" >&2; exit 2; }
  "$build/apps/civnav-import/civnav-import" plaza "$data" --out "$log" \
    ${degrade:+--degrade-odometry "$degrade"} > "$work/input.txt"
  echo "input: civnav-import plaza $data${degrade:+ --degrade-odometry $degrade}"
fi
echo "beacon-slam --config $config${particles:+ --particles $particles}; civnav-eval (truth frame / after SE(2))"
# field NAME FILE: the value of NAME=... in a summary line.
field() { grep -o "$1=[^,; ]*" "$2" | tail -1 | cut -d= -f2; }
# col CSV KEYCOL KEY [KEYCOL2 KEY2] COLUMN: one field of the row that matches.
col() {
  awk -F, -v k1="$2" -v v1="$3" -v k2="$4" -v v2="$5" -v c="$6" '
    NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next }
    $h[k1] == v1 && (k2 == "" || $h[k2] == v2) { print $h[c]; exit }' "$1"
}
printf "%-5s %-8s %-15s %-15s %-7s %-8s %-9s %-8s %-9s %-8s %-22s %s\n" seed beacons "RMS/max truth" \
  "RMS/max SE(2)" scale RMS_sim ATE_truth ATE_SE2 coverage missing "NEES map, path (truth)" \
  filter_cpu_s
rows="$work/rows.txt"
: > "$rows"
for s in $seeds; do
  res="$work/seed$s"
  "$build/apps/beacon-slam/beacon-slam" --config "$config" --in "file://$log?speed=0" \
    --out "file://$res.lcmlog?mode=w" --results "$res" --seed "$s" ${particles:+--particles "$particles"} \
    > "$res.txt" 2>&1
  "$build/apps/civnav-eval/civnav-eval" --truth "$log" --run "$res.lcmlog" --results "$res/eval" \
    --beacons "$res/beacons.csv" --path "$res/path.tum" > "$res.eval.txt"
  b="$res/eval/beacon_summary.csv" p="$res/eval/path_summary.csv"
  bt_rms=$(col "$b" estimate beacons.csv frame truth rms_m); bt_max=$(col "$b" estimate beacons.csv frame truth max_m)
  bs_rms=$(col "$b" estimate beacons.csv frame 'SE(2)' rms_m); bs_max=$(col "$b" estimate beacons.csv frame 'SE(2)' max_m)
  scale=$(col "$b" estimate beacons.csv frame similarity scale)
  sim_rms=$(col "$b" estimate beacons.csv frame similarity rms_m)
  n=$(col "$b" estimate beacons.csv frame truth beacons); nt=$(col "$b" estimate beacons.csv frame truth truth_beacons)
  nees_b=$(col "$b" estimate beacons.csv frame truth mean_nees)
  ate=$(col "$p" estimate path.tum "" "" ate_m); ate2=$(col "$p" estimate path.tum "" "" ate_se2_m)
  cov=$(col "$p" estimate path.tum "" "" coverage)
  nees_p=$(col "$p" estimate CIVNAV_ROBOT_POSE "" "" mean_nees)
  cpu=$(field filter_cpu_s "$res.txt")
  echo "$s $bt_rms $bt_max $bs_rms $bs_max $scale $ate $ate2 $cov $((nt - n)) $nees_b $nees_p $cpu $sim_rms" >> "$rows"
  LC_ALL=C printf "%-5s %-8s %-15s %-15s %-7.4f %-8.3f %-9.3f %-8.3f %-9s %-8s %-22s %s\n" "$s" "$n/$nt" \
    "$(printf '%.3f / %.3f' "$bt_rms" "$bt_max")" "$(printf '%.3f / %.3f' "$bs_rms" "$bs_max")" \
    "$scale" "$sim_rms" "$ate" "$ate2" "$(printf '%.1f%%' "$(echo "$cov * 100" | bc -l)")" "$((nt - n))" \
    "$(printf '%.3g, %.3g' "$nees_b" "$nees_p")" "$cpu"
done
# Medians and worst (largest) per column.
LC_ALL=C awk '
  { for (i = 2; i <= NF; i++) v[i, NR] = $i; n = NR; nf = NF }
  END {
    for (i = 2; i <= nf; i++) {
      m = 0; for (r = 1; r <= n; r++) { a[r] = v[i, r] + 0 }
      for (r = 1; r <= n; r++) for (q = r + 1; q <= n; q++) if (a[q] < a[r]) { t = a[r]; a[r] = a[q]; a[q] = t }
      med[i] = (n % 2) ? a[(n + 1) / 2] : 0.5 * (a[n / 2] + a[n / 2 + 1]); worst[i] = a[n]; best[i] = a[1]
    }
    printf "median: beacons RMS/max truth %.3f / %.3f, after SE(2) %.3f / %.3f m, scale %.4f (RMS after it %.3f m); ATE truth %.3f, after SE(2) %.3f m; coverage %.1f%%; missing %d; NEES map %.3g, path %.3g; filter_cpu_s %.3f\n", med[2], med[3], med[4], med[5], med[6], med[14], med[7], med[8], 100 * med[9], med[10], med[11], med[12], med[13]
    printf "worst:  beacons RMS/max truth %.3f / %.3f, after SE(2) %.3f / %.3f m; ATE truth %.3f, after SE(2) %.3f m; coverage %.1f%%; missing %d; filter_cpu_s %.3f\n", worst[2], worst[3], worst[4], worst[5], worst[7], worst[8], 100 * best[9], worst[10], worst[13]
  }' "$rows"
