"""The tracer's answers do not move when its pricing changes (issue 17).

test/data/trace_reference.npz holds the polygons that the tracer with a fresh LU per pivot
(commit 0e6a3e3) gave on test_core_tracing.py's 500 seeded stances (1-6 points, 3-64
generators, emax 0-5 N, normals tilted up to 120 degrees); test_core_tracing.py holds that
tracer to cdd and to an independent LP. Today's tracer must give the same regions: the
same emptiness, boundedness, vertex count and rays, and vertices within 1e-9 m
(Hausdorff distance).
"""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from robust_equilibrium_ros import build_model
from make_trace_reference import seeded_cases
from test_core_tracing import same_directions, vertex_hausdorff

REFERENCE = Path(__file__).parent / "data" / "trace_reference.npz"


def reference_polygons():
    data = np.load(REFERENCE)
    v = r = e = 0
    for flags, edges in zip(data["flags"], data["edges"]):
        ok, empty, bounded, vertex_count, ray_count = (int(x) for x in flags)
        yield SimpleNamespace(ok=ok == 1, empty=bool(empty), bounded=bool(bounded),
                              vertices=data["vertices"][v:v + vertex_count],
                              unbounded_directions=data["rays"][r:r + ray_count],
                              normals=data["normals"][e:e + edges],
                              offsets=data["offsets"][e:e + edges])
        v, r, e = v + vertex_count, r + ray_count, e + edges


@pytest.mark.parametrize("part", range(5))
def test_tracer_gives_the_recorded_polygons(part):
    cases = list(zip(seeded_cases(), reference_polygons()))
    assert len(cases) == 500
    for (raw, generators, emax), expected in cases[100 * part:100 * (part + 1)]:
        assert expected.ok
        traced = build_model(raw.contact_set(), "pp", generators, emax).support_polygon()
        assert traced.empty == expected.empty
        if expected.empty:
            continue
        assert traced.bounded == expected.bounded
        assert same_directions(traced.unbounded_directions, expected.unbounded_directions,
                               1e-9)
        assert traced.vertices.shape == expected.vertices.shape
        if expected.vertices.shape[0]:
            assert vertex_hausdorff(traced, expected) <= 1e-9
        else:                   # half-planes, strips, lines: their edges
            np.testing.assert_allclose(traced.normals, expected.normals, atol=1e-9)
            np.testing.assert_allclose(traced.offsets, expected.offsets, atol=1e-9)
