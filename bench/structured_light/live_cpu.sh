#!/usr/bin/env bash
# stripe-to-scan's CPU use at 30 Hz, live through LCM (docs/stripe.md, "Program"):
#
#   bench/structured_light/live_cpu.sh [BUILD_DIR [KHERA_DIR [SECONDS]]]
#
# (defaults build, ../shared/data/stripe/khera, 10). Makes a 30 Hz image log of the Khera images
# (the folder repeated; every message differs by its utime) in two forms: the JPEG files as they
# are (PIXEL_JPEG, what a camera on LCM often sends) and decoded to raw BGR8 640x480
# (`civnav-import images --decode true`). For each, inside a private network namespace
# (`unshare -n`: only its own loopback exists, with multicast routed to it, ttl=0; nothing can
# reach a real interface), it starts stripe-to-scan with the shipped config on udpm, replays the
# log with `lcm-logplayer --speed 1` (30 frames per second), and reads the program's CPU time
# (user + system, /proc/PID/stat) from after its start-up (config, camera, validity mask) to the
# end of the replay. Prints, per form: frames played, received and published (the summary line),
# CPU seconds, wall seconds, and the share of one core. Needs root (or unprivileged user namespaces: unshare -rn).
# STRIPE_PERF=DIR also records the program with `perf record -g` during the replay, into
# DIR/jpeg.perf.data and DIR/raw.perf.data (the CPU figures then include perf's own overhead).
set -euo pipefail
build=${1:-build}
khera=${2:-../shared/data/stripe/khera}
seconds=${3:-10}
stripe=$build/apps/stripe-to-scan/stripe-to-scan
import=$build/apps/civnav-import/civnav-import
config=${STRIPE_CONFIG:-$(dirname "$0")/../../config/stripe_to_scan.ini}  # STRIPE_CONFIG: another config
for f in "$stripe" "$import" "$khera/calib_transcribed.yaml"; do
  [ -e "$f" ] || { echo "live_cpu.sh: $f is missing" >&2; exit 2; }
done
command -v lcm-logplayer > /dev/null || { echo "live_cpu.sh: lcm-logplayer not installed" >&2; exit 2; }
if [ "$(id -u)" = 0 ]; then ns="unshare -n"; else ns="unshare -rn"; fi
$ns true || { echo "live_cpu.sh: cannot make a network namespace ($ns)" >&2; exit 2; }

work=$(mktemp -d /tmp/civnav_live_cpu.XXXXXX)
trap 'rm -rf "$work"' EXIT
frames=$((seconds * 30))
repeats=$(((frames + 9) / 10))
inputs=()
for _ in $(seq "$repeats"); do inputs+=("$khera"); done
plane=0.04493705,-0.93709475,0.3461706,-0.16562456  # laser_plane_ABCD of calib_transcribed.yaml
url='udpm://239.255.76.67:7667?ttl=0'
# The program's socket asks for a 4 MB buffer (a raw 640x480 BGR8 frame is 0.9 MB, sent as one
# burst of fragments; the kernel's default buffer holds less than one); net.core.rmem_max caps it.
in_url='udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304'
ticks=$(getconf CLK_TCK)
perf_dir=${STRIPE_PERF:-}

for form in jpeg raw; do
  decode=false
  [ "$form" = raw ] && decode=true
  "$import" images "${inputs[@]}" --fps 30 --decode "$decode" --out "$work/$form.lcmlog" > /dev/null
  cat > "$work/run.sh" <<SCRIPT
set -e
ip link set lo up multicast on
ip route add 224.0.0.0/4 dev lo
"$stripe" --config "$config" --camera "$khera/calib_transcribed.yaml" --laser-plane $plane \
  --in '$in_url' --out 'file://$work/$form.profiles.lcmlog?mode=w' > "$work/$form.out" 2>&1 &
pid=\$!
sleep 2
c0=\$(awk '{print \$14 + \$15}' /proc/\$pid/stat); t0=\$(date +%s.%N)
if [ -n "$perf_dir" ]; then perf record -g -o "$perf_dir/$form.perf.data" -p \$pid 2> /dev/null & perf_pid=\$!; fi
lcm-logplayer --speed 1 --lcm-url '$url' "$work/$form.lcmlog"
if [ -n "$perf_dir" ]; then kill -INT \$perf_pid; wait \$perf_pid || true; fi
sleep 0.5
c1=\$(awk '{print \$14 + \$15}' /proc/\$pid/stat); t1=\$(date +%s.%N)
kill -INT \$pid
wait \$pid
echo "\$c0 \$c1 \$t0 \$t1" > "$work/$form.cpu"
SCRIPT
  $ns bash "$work/run.sh"
  read -r c0 c1 t0 t1 < "$work/$form.cpu"
  summary=$(grep '^stripe-to-scan:' "$work/$form.out" || cat "$work/$form.out")
  awk -v c0="$c0" -v c1="$c1" -v t0="$t0" -v t1="$t1" -v hz="$ticks" -v form="$form" \
      -v frames="$frames" 'BEGIN {
    cpu = (c1 - c0) / hz; wall = t1 - t0;
    printf "%s: %d frames played at 30 Hz, cpu %.2f s over %.2f s wall = %.1f%% of one core\n",
           form, frames, cpu, wall, 100 * cpu / wall }'
  echo "  $summary"
done
