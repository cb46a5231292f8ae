#!/usr/bin/env bash
# bidir's ray queries against Mitsuba 3's on the same rays and mesh, side by side: bidir
# bench-rays writes its ray sets once (--save-rays), then the two take turns, round after
# round, each timing every set (best of RUNS per round), and the medians over the rounds and
# their ratios are printed. Taking turns is the point: this 2-core machine's speed drifts by a
# third between quarter hours, so figures from different hours do not compare.
#
#   MITSUBA_PYTHON=.venv-mitsuba/bin/python docs/bench_against_mitsuba.sh [SCENE]
#
# MITSUBA_PYTHON is a Python with Mitsuba 3 and numpy (python3 -m venv .venv-mitsuba &&
# .venv-mitsuba/bin/pip install mitsuba==3.9.1 numpy; its llvm variants need LLVM's shared
# library, on Debian `apt-get install libllvm19`). ROUNDS (default 5) and RUNS (default 3)
# set the effort. Replays run docs/mitsuba_rays.py.
set -euo pipefail
cd "$(dirname "$0")/.."
SCENE=${1:-assets/cornell_spheres/scene.gltf}
ROUNDS=${ROUNDS:-5}
RUNS=${RUNS:-3}
PY=${MITSUBA_PYTHON:?set MITSUBA_PYTHON to a Python with mitsuba and numpy}
work=target/against-mitsuba
mkdir -p "$work"
cargo build --release --quiet
target/release/bidir bench-rays "$SCENE" --runs 1 --save-rays "$work/rays.bin" > /dev/null 2>&1
for round in $(seq "$ROUNDS"); do
  target/release/bidir bench-rays "$SCENE" --runs "$RUNS" --json "$work/bidir-$round.json" > /dev/null 2>&1
  "$PY" docs/mitsuba_rays.py "$SCENE" "$work/rays.bin" --runs "$RUNS" --json "$work/mitsuba-$round.json" > /dev/null
done
python3 - "$work" "$ROUNDS" <<'EOF'
import json, statistics, sys
work, rounds = sys.argv[1], int(sys.argv[2])
def rates(name, get):
    return [get(json.load(open(f"{work}/{name}-{r}.json"))) for r in range(1, rounds + 1)]
b0 = json.load(open(f"{work}/bidir-1.json"))
m0 = json.load(open(f"{work}/mitsuba-1.json"))
print(f"{b0['scene']}: {b0['triangles']} triangles; bidir on {b0['adapter']}, Mitsuba {m0['mitsuba']} "
      f"{m0['variant']}; medians of {rounds} interleaved rounds, each the best of {b0['runs']} runs")
print()
print("| rays | query | bidir | Mitsuba | Mitsuba / bidir |")
print("|---|---|---|---|---|")
for s in b0["sets"]:
    name = s["name"]
    for query, mkey in (("closest", "closest_rays_per_second"), ("any_hit", "any_hit_rays_per_second")):
        b = statistics.median(rates("bidir", lambda j: next(x for x in j["sets"] if x["name"] == name)[query]["rays_per_second"]))
        m = statistics.median(rates("mitsuba", lambda j: j["sets"][name][mkey]))
        print(f"| {name} | {query.replace('_', ' ')} | {b / 1e6:.2f} M/s | {m / 1e6:.2f} M/s | {m / b:.1f}× |")
EOF
