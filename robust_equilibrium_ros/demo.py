"""Core demo (no ROS): a biped on flat ground and on slopes, every method side by side.

Run with ``python -m robust_equilibrium_ros.demo`` (``make demo`` runs it before the node
demo). Prints each method's support polygon and its verdicts and margins for a few CoMs.
"""
from __future__ import annotations

import numpy as np

from . import ContactSet, available_methods, build_model
from .examples import sloped_biped
from .methods.incremental import IncrementalModel

SCENES = {
    "flat ground": sloped_biped(),
    "both feet on a 20 deg slope (pitch)": sloped_biped((0.0, -0.35), (0.0, -0.35), friction=0.5),
    "left foot on a 25 deg step edge, 0.15 m up": sloped_biped((0.44, 0.0), (0.0, 0.0), step=0.15),
}
COMS = np.array([[0.0, 0.0, 0.9], [0.05, 0.08, 0.9], [0.0, 0.17, 0.9], [0.15, 0.0, 0.9],
                 [0.1, 0.1, 0.9]])


def describe_polygon(model) -> str:
    if not model.has_region:
        return "(no polygon: one LP per CoM)"
    polygon = model.support_polygon()
    if polygon.empty:
        return "empty: no CoM allows equilibrium"
    # 4 decimals: a robust stance's polygon has vertices 0.1 mm apart, which 3 decimals
    # would print as repeats
    text = " ".join(f"({x:+.4f},{y:+.4f})" for x, y in polygon.vertices)
    count = f"{len(polygon.vertices)} vertices: "
    return count + (text if polygon.bounded else text + "  [unbounded]")


def show_scene(title: str, stance: ContactSet, emax: float) -> None:
    print(f"\n== {title}  (k = {stance.size} points, mu = {stance.friction[0]}, "
          f"emax = {emax} N)")
    header = "   method  " + "  ".join(f"({x:+.2f},{y:+.2f})" for x, y, _ in COMS)
    rows = []
    for method in available_methods():
        try:
            model = build_model(stance, method, generators=8, emax=emax)
        except ValueError as error:
            print(f"   {method:>6}  refused: {error}")
            continue
        if isinstance(model, IncrementalModel):
            model.converge(1e-4)      # show the polygon it converges to, not its first guess
        result = model.check(COMS)
        cells = "  ".join(f"{'yes' if ok else ' no'} {margin:+7.3f}" if not np.isnan(margin)
                          else f"{'yes' if ok else ' no'}    n/a "
                          for ok, margin in zip(result.equilibrium, result.margin))
        rows.append(f"   {method:>6}  {cells}")
        print(f"   {method:>6}  polygon: {describe_polygon(model)}")
    print(header)
    print("\n".join(rows))


def main() -> None:
    print("robust_equilibrium_ros core demo: verdict and signed margin [m] per CoM")
    for title, stance in SCENES.items():
        show_scene(title, stance, emax=0.0)
    # emax is per contact point: 8 points x l_i must stay below the weight (530 N)
    show_scene("flat ground, robust to 5 N force errors", SCENES["flat ground"], emax=5.0)
    show_scene("left foot on the step edge, robust to 5 N force errors",
               SCENES["left foot on a 25 deg step edge, 0.15 m up"], emax=5.0)
    show_scene("flat ground, 20 N force errors: 8 x 77 N of margin exceed the weight",
               SCENES["flat ground"], emax=20.0)


if __name__ == "__main__":
    main()
