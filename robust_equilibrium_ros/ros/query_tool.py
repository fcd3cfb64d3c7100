"""``equilibrium_query``: ask the running equilibrium node from a terminal, readably.

    equilibrium_query 0,0 0.05,0.1,0.9 0.3,0      # one line per CoM: yes/no, margin, status
    equilibrium_query --json 0,0                  # a JSON list, for scripts
    equilibrium_query --stance config/biped_stance.yaml 0,0 --plot stance.png
    equilibrium_query --watch                     # every result on ~/result, whoever asked
    equilibrium_query --node /robot1/robust_equilibrium 0,0

CoMs are ``X,Y`` or ``X,Y,Z`` [m] in the stance's frame (by default the frame of the node's
latched support polygon, else ``world``; ``--frame`` sets it). ``--stance`` publishes a
stance file (reliable, transient local, as the node expects) before asking. Exit codes:
0 answered; 1 no node answered within ``--timeout`` or the node refused the stance;
2 bad command line.
"""
from __future__ import annotations

import argparse
import json
import math
import queue
import re
import sys
import threading
import time

import numpy as np
import rclpy
from geometry_msgs.msg import PoseArray
from rclpy.executors import SingleThreadedExecutor

from . import cdr
from .conversions import contact_poses
from .demo_client import STATUS_TEXT, EquilibriumClient
from .engine import Status
from .node import NODE_NAME, latched_qos, spin
from .stance_file import StanceSpec, load_stance

EXIT_OK, EXIT_NO_ANSWER, EXIT_USAGE = 0, 1, 2


def parse_com(text: str) -> tuple[float, float, float]:
    """``"X,Y"`` or ``"X,Y,Z"`` [m] -> (x, y, z); z defaults to 0 (it plays no role)."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in (2, 3):
        raise argparse.ArgumentTypeError(f"{text!r}: a CoM is X,Y or X,Y,Z in metres")
    return (values[0], values[1], values[2] if len(values) == 3 else 0.0)


_COM_TOKEN = re.compile(r"^[-+]?(\d|\.\d|nan|inf)[^,]*(,[^,]+){1,2}$", re.IGNORECASE)


def coms_last(argv: list[str]) -> list[str]:
    """The arguments with every CoM moved, in order, behind ``--``: argparse would take
    ``-0.1,0`` for an option."""
    if "--" in argv:
        return argv
    coms = [a for a in argv if _COM_TOKEN.match(a)]
    return [a for a in argv if not _COM_TOKEN.match(a)] + (["--"] + coms if coms else [])


def node_path(name: str) -> str:
    """``robust_equilibrium`` or ``/robot1/robust_equilibrium`` -> an absolute name."""
    return name if name.startswith("/") else "/" + name


def status_name(code: int) -> str:
    return STATUS_TEXT.get(int(code), f"status {int(code)}")


def stance_name(sec: int, nanosec: int) -> str:
    return "none" if (sec, nanosec) == (0, 0) else f"{sec}.{nanosec:09d}"


def points_as_dicts(cloud: cdr.ResultCloud) -> list[dict]:
    """The result points as JSON-ready objects (NaN margin -> null)."""
    return [{"x": float(p["x"]), "y": float(p["y"]), "z": float(p["z"]),
             "equilibrium": bool(p["equilibrium"]),
             "margin": float(p["margin"]) if math.isfinite(p["margin"]) else None,
             "status": int(p["status"]), "status_name": status_name(p["status"]),
             "stance_sec": int(p["stance_sec"]), "stance_nanosec": int(p["stance_nanosec"])}
            for p in cloud.points]


def result_text(cloud: cdr.ResultCloud) -> str:
    """A readable table: a title line (query stamp, frame, answering stance), one line
    per CoM."""
    points = cloud.points
    stance = (stance_name(int(points["stance_sec"][0]), int(points["stance_nanosec"][0]))
              if len(points) else "-")
    header = cloud.header
    lines = [f"query {header.sec}.{header.nanosec:09d} in frame {header.frame_id!r}, "
             f"{len(points)} CoM(s), answered on stance {stance}",
             f"  {'x [m]':>8} {'y [m]':>8} {'z [m]':>8}  {'equilibrium':<11}  "
             f"{'margin [m]':>10}  status"]
    for p in points:
        margin = f"{p['margin']:+.4f}" if math.isfinite(p["margin"]) else "-"
        lines.append(f"  {p['x']:8.3f} {p['y']:8.3f} {p['z']:8.3f}  "
                     f"{'yes' if p['equilibrium'] else 'no':<11}  {margin:>10}  "
                     f"{status_name(p['status'])}")
    return "\n".join(lines)


class QueryClient(EquilibriumClient):
    """The demo's client, plus a queue of every result (``--watch``) and the latched
    stance on ~/contacts (for ``--plot`` when no stance file is given)."""

    def __init__(self, name: str, server: str, frame_id: str, watch: bool):
        super().__init__(name, server=server, frame_id=frame_id)
        self.watched: queue.Queue[cdr.ResultCloud] | None = queue.Queue() if watch else None
        self.latched_contacts: cdr.PoseArrayView | None = None
        self.create_subscription(PoseArray, f"{server}/contacts", self._on_contacts,
                                 latched_qos(), raw=True)

    def _on_result(self, data: bytes) -> None:
        if self.watched is None:
            super()._on_result(data)
            return
        try:
            self.watched.put(cdr.decode_result_cloud(data))
        except cdr.CdrError as error:  # another publisher's cloud on the topic
            print(f"(a result that is not the node's layout: {error})", file=sys.stderr)

    def _on_contacts(self, data: bytes) -> None:
        try:
            self.latched_contacts = cdr.decode_pose_array(data)
        except cdr.CdrError:
            pass


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="equilibrium_query", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Ask the robust_equilibrium node whether CoMs are in static "
                    "equilibrium on its current stance.", epilog=__doc__.split("\n\n")[1])
    parser.add_argument("coms", nargs="*", type=parse_com, metavar="X,Y[,Z]",
                        help="CoM positions [m] in the stance's frame")
    parser.add_argument("--node", default="/" + NODE_NAME, type=node_path,
                        help="the node's name with its namespace (default: %(default)s)")
    parser.add_argument("--frame", default=None,
                        help="frame of the CoMs (default: the stance's frame)")
    parser.add_argument("--stance", metavar="FILE.yaml",
                        help="publish this stance first (see config/biped_stance.yaml)")
    parser.add_argument("--json", action="store_true",
                        help="print a JSON list of {x, y, z, equilibrium, margin, status}")
    parser.add_argument("--watch", action="store_true",
                        help="print every result on ~/result until Ctrl-C")
    parser.add_argument("--count", type=int, default=0, metavar="N",
                        help="with --watch: stop after N results")
    parser.add_argument("--plot", metavar="FILE.png",
                        help="draw the support polygon, the contacts and the CoMs")
    parser.add_argument("--timeout", type=float, default=5.0, metavar="SECONDS",
                        help="how long to wait for the node (default: %(default)s)")
    return parser


def main(args=None) -> int:
    """Console script ``equilibrium_query``."""
    parser = build_parser()
    argv = sys.argv[1:] if args is None else list(args)
    ros_args = argv[argv.index("--ros-args"):] if "--ros-args" in argv else []
    options = parser.parse_args(coms_last(argv[:len(argv) - len(ros_args)]))
    if not (options.coms or options.stance or options.watch):
        parser.error("give CoMs (X,Y[,Z]), --stance FILE.yaml or --watch")
    if options.plot and not _have_matplotlib():
        print("equilibrium_query: --plot needs matplotlib (pip install matplotlib)",
              file=sys.stderr)
        return EXIT_USAGE
    try:
        stance = load_stance(options.stance) if options.stance else None
    except ValueError as error:
        print(f"equilibrium_query: {error}", file=sys.stderr)
        return EXIT_USAGE
    rclpy.init(args=["equilibrium_query"] + ros_args)
    client = QueryClient(f"equilibrium_query_{time.time_ns() % 10**9}", options.node,
                         options.frame or (stance.frame_id if stance else "world"),
                         options.watch)
    executor = SingleThreadedExecutor()
    executor.add_node(client)
    spinner = threading.Thread(target=spin, args=(executor,), daemon=True)
    spinner.start()
    try:
        return run(client, options, stance)
    except KeyboardInterrupt:
        return EXIT_OK if options.watch else EXIT_NO_ANSWER
    except TimeoutError as error:
        print(f"equilibrium_query: {error}", file=sys.stderr)
        return EXIT_NO_ANSWER
    finally:
        rclpy.try_shutdown()  # wakes the spinning executor
        spinner.join(timeout=5.0)
        executor.shutdown(timeout_sec=1.0)
        client.destroy_node()


def run(client: QueryClient, options, stance: StanceSpec | None) -> int:
    """What the options ask for, in order: stance, query, plot, watch."""
    try:
        client.wait_for_server(options.timeout)
    except TimeoutError:
        raise TimeoutError(
            f"no node {options.node} answered within {options.timeout:g} s. Is "
            "equilibrium_node running on this ROS_DOMAIN_ID? A renamed or namespaced "
            "node needs --node /namespace/name.") from None
    stance_header = None
    if stance is not None:
        stamp = client.stamp()
        stance_header = client.publish_stance_poses(
            contact_poses(stance.points, stance.normals, stance.tangents),
            cdr.Header(stamp.sec, stamp.nanosec, stance.frame_id))
        client.wait_polygon(stance_header, options.timeout)
        if not options.json:
            print(f"stance {stance_name(stance_header.sec, stance_header.nanosec)}: "
                  f"{len(stance.points)} contacts in frame {stance.frame_id!r} published")
    elif options.frame is None:  # ask in the frame of the stance the node has
        polygon = client.latest_polygon(timeout=min(0.5, options.timeout))
        if polygon is not None and polygon.header.frame_id:
            client.frame_id = polygon.header.frame_id
    cloud = None
    if options.coms or stance is not None:
        coms = np.array(options.coms or [_probe(stance)], dtype=float)
        cloud = client.query(coms, options.timeout)
        if options.coms:
            print(json.dumps(points_as_dicts(cloud)) if options.json else result_text(cloud))
        refused = {Status.STANCE_INVALID, Status.INTERNAL_ERROR} & set(
            cloud.points["status"].tolist())
        if stance is not None and refused:
            print("equilibrium_query: the node refused this stance (status "
                  f"{status_name(min(refused))}); its log says why", file=sys.stderr)
            return EXIT_NO_ANSWER
    if options.plot:  # the stance probe is not drawn: only the CoMs asked about
        plot(options.plot, client, cloud if options.coms else None, stance, options.timeout)
    if options.watch:
        watch(client, options.json, options.count)
    return EXIT_OK


def _probe(stance: StanceSpec) -> tuple[float, float, float]:
    """One CoM above the contacts' centroid: its status says whether the stance is used."""
    centre = stance.points.mean(axis=0)
    return float(centre[0]), float(centre[1]), float(centre[2]) + 0.9


def watch(client: QueryClient, as_json: bool, count: int) -> None:
    """Print results as they arrive (``count`` of them, or until Ctrl-C)."""
    seen = 0
    while not count or seen < count:
        try:
            cloud = client.watched.get(timeout=0.2)
        except queue.Empty:
            continue
        seen += 1
        if as_json:
            print(json.dumps({"stamp": [cloud.header.sec, cloud.header.nanosec],
                              "frame_id": cloud.header.frame_id,
                              "points": points_as_dicts(cloud)}), flush=True)
        else:
            print(result_text(cloud) + "\n", flush=True)


def _have_matplotlib() -> bool:
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def plot(path: str, client: QueryClient, cloud: cdr.ResultCloud | None,
         stance: StanceSpec | None, timeout: float) -> None:
    """Draw the support polygon of the answering stance, its contacts and the CoMs
    coloured by verdict, top view, to ``path`` (PNG)."""
    import matplotlib
    matplotlib.use("Agg")  # files only: no display needed
    import matplotlib.pyplot as plt

    polygon = None
    if cloud is not None and len(cloud.points):
        answering = cdr.Header(int(cloud.points["stance_sec"][0]),
                               int(cloud.points["stance_nanosec"][0]))
        try:
            polygon = client.wait_polygon(answering, min(timeout, 2.0))
        except TimeoutError:
            polygon = None
    else:
        polygon = client.latest_polygon(min(timeout, 1.0))
    if stance is not None:
        contacts = stance.points
    elif client.latched_contacts is not None:
        contacts = client.latched_contacts.positions
    else:
        contacts = np.zeros((0, 3))
    figure, axes = plt.subplots(figsize=(6, 6))
    if polygon is not None and polygon.polygon.points:
        xy = np.array([[p.x, p.y] for p in polygon.polygon.points])
        axes.fill(xy[:, 0], xy[:, 1], color="tab:blue", alpha=0.2,
                  label="support polygon")
        axes.plot(*np.vstack([xy, xy[:1]]).T, color="tab:blue")
    if len(contacts):
        axes.plot(contacts[:, 0], contacts[:, 1], "kx", label="contacts")
    if cloud is not None and len(cloud.points):
        points = cloud.points
        answered = points["status"] == Status.ANSWERED
        drawable = np.isfinite(points["x"]) & np.isfinite(points["y"])
        for mask, colour, label in (
                (answered & (points["equilibrium"] == 1), "tab:green", "in equilibrium"),
                (answered & (points["equilibrium"] == 0), "tab:red", "not in equilibrium"),
                (~answered & drawable, "tab:gray", "not answered")):
            if mask.any():
                axes.scatter(points["x"][mask], points["y"][mask], c=colour, label=label,
                             zorder=3)
    title = "support polygon: none received"
    if polygon is not None:
        title = (f"stance {stance_name(polygon.header.stamp.sec, polygon.header.stamp.nanosec)}"
                 f" ({polygon.header.frame_id})")
    axes.set_title(title)
    axes.set_xlabel("x [m]")
    axes.set_ylabel("y [m]")
    axes.set_aspect("equal", adjustable="datalim")
    axes.grid(True, alpha=0.3)
    if axes.get_legend_handles_labels()[0]:
        axes.legend(loc="best", fontsize="small")
    figure.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(figure)
    print(f"plot: {path}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
