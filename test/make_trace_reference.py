"""Record the tracer's polygons on test_core_tracing.py's 500 seeded stances (test/data).

test_core_tracing.py holds the tracer to cdd on these stances; this file keeps one run of the
tracer itself (the code before the rank-one pricing of issue 17, commit 0e6a3e3) so that a
later tracer can be held to it to 1e-9 m: test_core_trace_reference.py. Run from the repository
root (PYTHONPATH=. python test/make_trace_reference.py) only when the reference is meant to
change; it draws the stances exactly as test_core_tracing.py does (same seeds, same order).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

from robust_equilibrium_ros import build_model  # noqa: E402
from robust_equilibrium_ros.errors import EquilibriumError  # noqa: E402
from test_core_tracing import CHUNK, GENERATOR_CHOICES, STANCES, random_point_stance  # noqa: E402

OUTPUT = Path(__file__).parent / "data" / "trace_reference.npz"


def seeded_cases():
    """(raw stance, generators, emax) in test_core_tracing.py's order and draw."""
    for chunk in range(STANCES // CHUNK):
        rng = np.random.default_rng(8000 + chunk)
        for _ in range(CHUNK):
            raw = random_point_stance(rng)
            generators = int(rng.choice(GENERATOR_CHOICES))
            emax = float(rng.choice([0.0, 0.0, 0.5, 2.0, 5.0]))
            yield raw, generators, emax


def main() -> None:
    flags, counts, vertices, rays, normals, offsets = [], [], [], [], [], []
    for raw, generators, emax in seeded_cases():
        try:
            polygon = build_model(raw.contact_set(), "pp", generators, emax).support_polygon()
        except EquilibriumError:
            flags.append((-1, 0, 0, 0, 0))
            continue
        flags.append((1, int(polygon.empty), int(polygon.bounded), polygon.vertices.shape[0],
                      polygon.unbounded_directions.shape[0]))
        vertices.append(polygon.vertices)
        rays.append(polygon.unbounded_directions)
        # edges only where no vertex carries the region (half-planes, strips, lines)
        lines = polygon.vertices.shape[0] == 0 and not polygon.empty
        normals.append(polygon.normals if lines else np.zeros((0, 2)))
        offsets.append(polygon.offsets if lines else np.zeros(0))
        counts.append(polygon.normals.shape[0] if lines else 0)
    np.savez_compressed(OUTPUT, flags=np.array(flags, dtype=np.int64),
                        edges=np.array(counts, dtype=np.int64),
                        vertices=np.vstack(vertices), rays=np.vstack(rays),
                        normals=np.vstack(normals), offsets=np.concatenate(offsets))
    print(f"{OUTPUT}: {len(flags)} stances, {OUTPUT.stat().st_size} bytes")


if __name__ == "__main__":
    main()
