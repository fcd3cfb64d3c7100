"""A small controller client of the ``robust_equilibrium`` node (``equilibrium_demo_client``).

It is also the example to copy: :class:`~robust_equilibrium_ros.ros.client.EquilibriumClient`
(client.py) publishes a stance, sends CoM batches and matches each result to its query by
the header stamp (the node copies the query's header into the result). The demo publishes a
biped stance, asks about a row of CoMs, switches to single support, asks again, prints
tables and exits.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np
import rclpy
from geometry_msgs.msg import PolygonStamped

from ..examples import biped_stance
from .client import NODE_NAME, EquilibriumClient, result_text, spin_in_background



def polygon_text(polygon: PolygonStamped) -> str:
    """The support polygon's vertices in one line (or that it is empty)."""
    if not polygon.polygon.points:
        return "  support polygon: empty (no CoM position is in equilibrium)"
    vertices = " ".join(f"({p.x:+.3f},{p.y:+.3f})" for p in polygon.polygon.points)
    return f"  support polygon ({len(polygon.polygon.points)} vertices): {vertices}"


def run_demo(client: EquilibriumClient, out=print) -> None:
    """The demo scenario: double support, a CoM sweep, single support, the same sweep."""
    sweep = np.column_stack([np.zeros(7), np.linspace(-0.3, 0.3, 7), np.full(7, 0.9)])
    sweep = np.vstack([sweep, [[np.nan, 0.0, 0.9]]])  # a controller bug: NaN CoM
    for title, single in (("double support (both feet, 0.2 m apart)", False),
                          ("single support (right foot only)", True)):
        points, normals, tangents = biped_stance(step_length=0.1, single_support=single)
        stance = client.publish_stance(points, normals, tangents)
        out(f"\n== stance: {title}")
        out(polygon_text(client.wait_polygon(stance)))
        out("  CoM sweep across the feet (x = 0):")
        out(result_text(client.query(sweep)))
        time.sleep(0.3)  # ip/ipr: the node republishes the polygon the queries refined
        out(polygon_text(client.wait_polygon(stance)) + "  <- after the queries")


def main(args=None) -> int:
    """Console script ``equilibrium_demo_client``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", default="/" + NODE_NAME, help="the node's namespace")
    parser.add_argument("--frame-id", default="world")
    parser.add_argument("--timeout", type=float, default=20.0, help="wait for the node [s]")
    options, ros_args = parser.parse_known_args(args)
    rclpy.init(args=ros_args)
    client = EquilibriumClient(server=options.server, frame_id=options.frame_id)
    executor, spinner = spin_in_background(client)
    try:
        client.wait_for_server(options.timeout)
        run_demo(client)
        return 0
    except (TimeoutError, KeyboardInterrupt) as error:
        print(f"demo client: {error or 'interrupted'}", file=sys.stderr)
        return 1
    finally:
        rclpy.try_shutdown()  # wakes the spinning executor
        spinner.join(timeout=5.0)
        executor.shutdown(timeout_sec=1.0)
        client.destroy_node()


if __name__ == "__main__":
    sys.exit(main())
