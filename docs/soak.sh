#!/usr/bin/env bash
# Soak benchmark of the interactive viewer (issue 15): runs `bidir view` under Xvfb for a
# while at one image size and records its resident memory (RSS) every interval, so that a
# leak shows as growth. Not a CI test: it takes as long as you ask.
#
#   bash docs/soak.sh [SIZE] [MINUTES] [INTERVAL_SECONDS] [extra `bidir view` options…]
#   bash docs/soak.sh 64 30 60          # the issue's runs: 64² and 512², 30 minutes each
#   bash docs/soak.sh 512 30 60
#
# Writes docs/results/soak-SIZE.csv (seconds, RSS in MiB) and prints the growth from the
# first sample after warm-up (the first interval: pipelines, the first iterations) to the last.
# Needs Xvfb (apt-get install xvfb) and a release build (cargo build --release), or the
# binary to run in $BIDIR.
set -euo pipefail
cd "$(dirname "$0")/.."
size=${1:-64}
minutes=${2:-30}
interval=${3:-60}
shift $(($# < 3 ? $# : 3))
bin=${BIDIR:-target/release/bidir}
[ -x "$bin" ] || cargo build --release
out=docs/results/soak-$size.csv
mkdir -p docs/results
seconds=$((minutes * 60))

display=:$((90 + RANDOM % 100))
Xvfb "$display" -screen 0 1280x800x24 -nolisten tcp > /dev/null 2>&1 &
xvfb=$!
trap 'kill $xvfb 2> /dev/null || true' EXIT
sleep 1

DISPLAY=$display "$bin" view --width "$size" --height "$size" \
    --exit-after-seconds "$((seconds + interval))" "$@" > /tmp/bidir-soak-$size.log 2>&1 &
viewer=$!
echo "seconds,rss_mib" > "$out"
start=$(date +%s)
while kill -0 $viewer 2> /dev/null; do
    now=$(($(date +%s) - start))
    rss=$(awk '/^VmRSS/ {print $2}' /proc/$viewer/status 2> /dev/null || true)
    [ -n "$rss" ] && printf '%d,%.1f\n' "$now" "$(echo "$rss / 1024" | bc -l)" >> "$out"
    [ "$now" -ge "$seconds" ] && break
    sleep "$interval"
done
wait $viewer || { echo "the viewer failed: see /tmp/bidir-soak-$size.log"; exit 1; }
grep -E "spp|frames" /tmp/bidir-soak-$size.log | tail -2 || true
awk -F, -v s="$size" 'NR == 3 {first = $2; t0 = $1} NR > 1 {last = $2; t1 = $1}
    END {printf "viewer at %s²: RSS %.1f MiB at %d s, %.1f MiB at %d s: %+.1f MiB\n",
         s, first, t0, last, t1, last - first}' "$out"
