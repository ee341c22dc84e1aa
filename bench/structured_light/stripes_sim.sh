#!/usr/bin/env bash
# The simulator's centre-accuracy, reflection, two-path and coverage targets of stripe-to-scan
# (docs/stripe.md, "Simulator"), through the real programs and file:// logs:
#
#   bench/structured_light/stripes_sim.sh [BUILD_DIR [OUT_DIR]]
#
# (defaults build, /tmp/civnav_stripes_sim). For stripe sigma 1, 2 and 3 px
# (config/stripes_sigma{1,2,3}_scenario.ini: amplitude 80% of full scale, noise sigma 2% of full
# scale, reflections in 20% of the columns), runs
#   civnav-sim -> stripe-to-scan (the config as shipped: the fast path) and
#                 stripe-to-scan (the same config with [detector] path = reference)
#   -> civnav-eval --truth SIM --run FAST --reference REFERENCE
# and prints one table row per sigma from civnav-eval's stripes_summary.csv; then the reference
# path scored alone (civnav-eval --run REFERENCE). STRIPE_CONFIG=FILE runs it with another
# detector config.
set -euo pipefail
build=${1:-build}
out=${2:-/tmp/civnav_stripes_sim}
here=$(cd "$(dirname "$0")" && pwd)
cfgdir=$here/../../config
config=${STRIPE_CONFIG:-$cfgdir/stripe_to_scan.ini}
sim=$build/apps/civnav-sim/civnav-sim
stripe=$build/apps/stripe-to-scan/stripe-to-scan
eval=$build/apps/civnav-eval/civnav-eval
for f in "$sim" "$stripe" "$eval" "$config"; do
  [ -e "$f" ] || { echo "stripes_sim.sh: $f is missing" >&2; exit 2; }
done
mkdir -p "$out"
# The reference path: the same config, [detector] path = reference.
sed -E 's/^path *=.*/path = reference/' "$config" > "$out/reference.ini"
grep -q '^path = reference' "$out/reference.ini" || printf '\n[detector]\npath = reference\n' >> "$out/reference.ini"
camera=$cfgdir/stripes_sim_camera.yaml
echo "| stripe sigma (px) | centre RMS (px) | bound (px) | RMS / bound | right region, reflection columns | two paths RMS (px, same region) | other region | unpaired | coverage (fast) |"
echo "|---|---|---|---|---|---|---|---|---|"
for s in 1 2 3; do
  scen=$cfgdir/stripes_sigma${s}_scenario.ini
  plane=$(sed -n 's/^plane *= *\([^ ;]*\).*/\1/p' "$scen")
  "$sim" --config "$scen" --out "file://$out/sim$s.lcmlog?mode=w" > /dev/null
  for path in fast reference; do
    c=$config
    [ $path = reference ] && c=$out/reference.ini
    "$stripe" --config "$c" --camera "$camera" --laser-plane "$plane" \
      --in "file://$out/sim$s.lcmlog?speed=0" --out "file://$out/$path$s.lcmlog?mode=w" \
      --results "$out/$path$s" 2> /dev/null | tail -1 > "$out/$path$s.summary"
  done
  "$eval" --truth "$out/sim$s.lcmlog" --run "$out/fast$s.lcmlog" \
    --reference "$out/reference$s.lcmlog" --results "$out/eval$s" > "$out/eval$s.summary"
  "$eval" --truth "$out/sim$s.lcmlog" --run "$out/reference$s.lcmlog" \
    --results "$out/eval_reference$s" > "$out/eval_reference$s.summary"
  # Columns of stripes_summary.csv: see apps/civnav-eval/stripes.cpp.
  python3 - "$out/eval$s/stripes_summary.csv" "$s" <<'PY'
import csv, sys
r = next(csv.DictReader(open(sys.argv[1])))
f = lambda k: float(r[k])
i = lambda k: int(r[k])
print("| %s | %.4f | %.4f | %.2f | %d / %d (%.2f%%) | %.3f (%d) | %d | %d | %.4f |" % (
    sys.argv[2], f("clean_rms_px"), f("crb_px"), f("rms_over_crb"), i("reflection_right"),
    i("reflection_columns"), 100.0 * i("reflection_right") / max(1, i("reflection_columns")),
    f("two_path_rms_px"), i("two_path_same"), i("two_path_other"), i("two_path_unpaired"),
    f("coverage")))
PY
done
echo
echo "| stripe sigma (px), reference path alone | centre RMS (px) | RMS / bound | right region, reflection columns | coverage |"
echo "|---|---|---|---|---|"
for s in 1 2 3; do
  python3 - "$out/eval_reference$s/stripes_summary.csv" "$s" <<'PY'
import csv, sys
r = next(csv.DictReader(open(sys.argv[1])))
print("| %s | %.4f | %.2f | %s / %s (%.2f%%) | %.4f |" % (
    sys.argv[2], float(r["clean_rms_px"]), float(r["rms_over_crb"]), r["reflection_right"],
    r["reflection_columns"], 100.0 * int(r["reflection_right"]) / max(1, int(r["reflection_columns"])),
    float(r["coverage"])))
PY
done
