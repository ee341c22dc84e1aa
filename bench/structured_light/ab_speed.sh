#!/usr/bin/env bash
# Speed of two or more builds of civnav_stripe_speed_bench side by side (docs/stripe.md, "Speed"):
# the binaries run in turn, N rounds, pinned to core 1, each case for 0.2 s per run; prints the
# minimum and the median CPU time per case and binary. Alternating the binaries spreads the
# machine's load over all of them, so their ratio is steadier than that of two separate runs.
#
#   bench/structured_light/ab_speed.sh FILTER N BENCH_BINARY...
#   e.g. ab_speed.sh 'DetectOnly/1$|^Fast/1$' 3 /tmp/bench_main build/bench/structured_light/civnav_stripe_speed_bench
set -euo pipefail
filter=$1
rounds=$2
shift 2
out=$(mktemp)
trap 'rm -f "$out"' EXIT
for _ in $(seq "$rounds"); do
  for b in "$@"; do
    taskset -c 1 "$b" --benchmark_filter="$filter" --benchmark_min_time=0.2 \
      --benchmark_format=csv 2> /dev/null | grep -v '^name' | sed "s|^|$b,|"
  done
done > "$out"
python3 - "$out" <<'PY'
import collections, csv, statistics, sys
d = collections.defaultdict(list)
for row in csv.reader(open(sys.argv[1])):
    # binary, name, iterations, real_time, cpu_time, time_unit, ...
    scale = {"ns": 1e-3, "us": 1.0, "ms": 1e3}[row[5]]
    d[(row[1], row[0])].append(float(row[4]) * scale)
for (name, b), v in sorted(d.items()):
    print("%-16s %-60s min %8.1f us  median %8.1f us  (%d runs)" % (name, b, min(v), statistics.median(v), len(v)))
PY
