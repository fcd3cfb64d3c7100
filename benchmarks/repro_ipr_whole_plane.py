#!/usr/bin/env python3
"""Reproducer (found by benchmarks/fuzz_node.py): ipr never converges when the support
region is the whole plane.

A grasp-like stance (6 contacts on a sphere, normals pointing inwards, mu = 0.3) lets
every CoM be in equilibrium: pp says unbounded, 0 vertices. ip answers with 4 LPs in
total; ipr keeps solving ~13 LPs per CoM on every query and each check gets slower as its
polygon grows (0.8 s, then 1.5 s, ... per 100 CoMs). Verdicts stay right, but in the node
one such query blocks the 1 kHz stream for seconds (queries beyond qos_depth are lost).

    .venv/bin/python benchmarks/repro_ipr_whole_plane.py
"""
import time

import numpy as np

from robust_equilibrium_ros import ContactSet, build_model

POINTS = np.array([[0.2, 0, 0], [-0.2, 0, 0], [0, 0.2, 0], [0, -0.2, 0], [0, 0, 0.2],
                   [0, 0, -0.2]])
STANCE = ContactSet(POINTS, -POINTS / 0.2, 0.3, 54.0)


def main() -> int:
    polygon = build_model(STANCE, method="pp").support_polygon()
    print(f"pp: {len(polygon.vertices)} vertices, bounded {polygon.bounded}, "
          f"empty {polygon.empty}")
    rng = np.random.default_rng(0)
    batches = [np.column_stack([rng.uniform(-0.6, 0.6, (100, 2)), np.ones(100)])
               for _ in range(5)]
    for method in ("ip", "ipr"):
        model = build_model(STANCE, method=method)
        for index, coms in enumerate(batches):
            started = time.perf_counter()
            result = model.check(coms)
            print(f"{method} check {index}: {(time.perf_counter() - started) * 1e3:7.1f} ms, "
                  f"LPs so far {model.stats.lps}, all in equilibrium "
                  f"{bool(result.equilibrium.all())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
