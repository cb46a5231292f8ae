#!/usr/bin/env python3
"""Would a light hierarchy pay? The variance of picking one light among many (issue 15).

bidir picks a light in proportion to its power (an alias table, O(1) a sample). A light
hierarchy (Conty Estevez & Kulla 2018) picks in proportion to an estimate of each light's
contribution at the shading point instead, walking a tree of light clusters. This script
measures what that could gain on the scene where it matters most: many small lights of equal
power spread over a large area, seen from one end.

The scene: a hall 100 m × 10 m with a 3 m ceiling carrying 1000 × 100 = 100 000 square
lamps of 10 cm (equal power, facing down), and shading points on the floor in the first
10 m (what a camera at that end sees). For a point p, lamp i contributes (unoccluded, small-
lamp limit) f_i = L·a·cosθ_p·cosθ_i / d² = L·a·h² / d⁴. Next-event estimation picks lamp i
with probability p_i and estimates Σ f by f_I / p_I; its relative variance is
    V = Σ (f_i² / p_i) / (Σ f_i)² − 1,
which is 0 for the ideal p_i ∝ f_i. The script prints V, averaged over the points, for
  - power picking (bidir's alias table: p_i = 1/N here);
  - a two-level hierarchy: clusters of 10 × 10 lamps (1 m²) picked in proportion to
    Φ_c·h²/max(d_c, r_c)⁴ (d_c to the cluster's centre, r_c its half diagonal), then a lamp
    of the cluster in proportion to its power: the first two levels of a light tree;
  - a full tree's limit, p_i ∝ f_i evaluated per lamp (the bound a tree approaches).
The ratio of V between two pickings is the ratio of samples each needs for the same noise in
the direct light. Both cases are printed: the points in the first 10 m (seen from one end),
and over the whole hall (a camera that sees all lamps from above).

    python3 docs/light_selection.py [POINTS]      # default 48 points; pure Python, ~10 s
"""

import random
import sys


def measure(points, seen):
    """Mean relative variances (power, two-level, ideal) over floor points in x < seen."""
    nx, ny, pitch, h = 1000, 100, 0.1, 3.0
    lamps = [((i + 0.5) * pitch, (j + 0.5) * pitch) for i in range(nx) for j in range(ny)]
    n = len(lamps)
    cx, cy = 10, 10  # lamps per cluster side
    clusters = {}
    for k, (x, y) in enumerate(lamps):
        clusters.setdefault((int(x / (pitch * cx)), int(y / (pitch * cy))), []).append(k)
    rng = random.Random(1)
    v_power = v_two = v_ideal = 0.0
    for _ in range(points):
        px, py = rng.uniform(0.0, seen), rng.uniform(0.0, 10.0)
        f = [h * h / ((x - px) ** 2 + (y - py) ** 2 + h * h) ** 2 for x, y in lamps]
        total = sum(f)
        # Power picking: p_i = 1/n.
        v_power += n * sum(v * v for v in f) / total**2 - 1.0
        # Two levels: clusters by a bound on their contribution, then by power.
        weights = {}
        for key, members in clusters.items():
            mx = sum(lamps[k][0] for k in members) / len(members)
            my = sum(lamps[k][1] for k in members) / len(members)
            r2 = ((cx * pitch) ** 2 + (cy * pitch) ** 2) / 4.0
            d2 = max((mx - px) ** 2 + (my - py) ** 2 + h * h, r2)
            weights[key] = len(members) * h * h / d2**2
        wsum = sum(weights.values())
        second = 0.0
        for key, members in clusters.items():
            pc = weights[key] / wsum
            pi = pc / len(members)
            second += sum(f[k] * f[k] for k in members) / pi
        v_two += second / total**2 - 1.0
        v_ideal += 0.0
    return n, tuple(v / points for v in (v_power, v_two, v_ideal))


def main():
    points = int(sys.argv[1]) if len(sys.argv) > 1 else 48
    print("| floor points | lamps | V, power (bidir) | V, two-level | V, ideal | power / two-level |")
    print("|---|---|---|---|---|---|")
    for seen, what in [(10.0, "first 10 m"), (100.0, "whole hall")]:
        n, (v_power, v_two, v_ideal) = measure(points, seen)
        print(f"| {points} in the {what} | {n} | {v_power:.3f} | {v_two:.3f} | {v_ideal:.3f} "
              f"| {v_power / v_two:.0f}× |")


if __name__ == "__main__":
    main()
