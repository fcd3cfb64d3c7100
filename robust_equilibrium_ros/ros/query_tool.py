"""``equilibrium_query``: ask the running equilibrium node from a terminal, readably.

    equilibrium_query 0,0 0.05,0.1,0.9 0.3,0      # one line per CoM: yes/no, margin, status
    equilibrium_query --json 0,0                  # a JSON list, for scripts
    equilibrium_query --stance config/biped_stance.yaml 0,0 --plot stance.png
    equilibrium_query --watch                     # every result on ~/result, whoever asked
    equilibrium_query --node /robot1/robust_equilibrium 0,0
    equilibrium_query --accel 1.0,0,0 0.05,0,0.9 0.1,0,0.9 --plot a.png   # dynamic
    equilibrium_query --trajectory config/com_trajectory.yaml             # CoMs with accelerations

CoMs are ``X,Y`` or ``X,Y,Z`` [m] in the stance's frame (by default the frame of the node's
latched support polygon, else ``world``; ``--frame`` sets it). ``--stance`` publishes a
stance file (reliable, transient local, as the node expects) before asking. With
``--accel AX,AY,AZ`` [m/s^2] (one acceleration for every CoM) or ``--trajectory FILE.yaml``
(points with ``com`` and ``acc``, see trajectory_file.py) the CoMs go to
``~/query_trajectory`` (dynamic equilibrium; the height matters there); ``--plot`` then
draws the region of CoMs at the first CoM's height that balance the ``--accel``
acceleration, computed here with the node's parameters. Exit codes:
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
from .trajectory_file import TrajectorySpec, load_trajectory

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


def parse_acceleration(text: str) -> tuple[float, float, float]:
    """``"AX,AY,AZ"`` [m/s^2] -> (ax, ay, az), finite."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: an acceleration is AX,AY,AZ in m/s^2")
    return values[0], values[1], values[2]


_COM_TOKEN = re.compile(r"^[-+]?(\d|\.\d|nan|inf)[^,]*(,[^,]+){1,2}$", re.IGNORECASE)


def coms_last(argv: list[str]) -> list[str]:
    """The arguments with every CoM moved, in order, behind ``--``: argparse would take
    ``-0.1,0`` for an option."""
    if "--" in argv:
        return argv
    # the value of --accel looks like a CoM: it stays behind its option
    is_com = [bool(_COM_TOKEN.match(a)) and (i == 0 or argv[i - 1] != "--accel")
              for i, a in enumerate(argv)]
    coms = [a for a, com in zip(argv, is_com) if com]
    return [a for a, com in zip(argv, is_com) if not com] + (["--"] + coms if coms else [])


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
    parser.add_argument("--accel", type=parse_acceleration, metavar="AX,AY,AZ",
                        help="one CoM acceleration [m/s^2] for every CoM: dynamic "
                             "equilibrium on ~/query_trajectory")
    parser.add_argument("--trajectory", metavar="FILE.yaml",
                        help="CoMs with accelerations from a file (points: com, acc) on "
                             "~/query_trajectory")
    parser.add_argument("--timeout", type=float, default=5.0, metavar="SECONDS",
                        help="how long to wait for the node (default: %(default)s)")
    return parser


def main(args=None) -> int:
    """Console script ``equilibrium_query``."""
    parser = build_parser()
    argv = sys.argv[1:] if args is None else list(args)
    ros_args = argv[argv.index("--ros-args"):] if "--ros-args" in argv else []
    options = parser.parse_args(coms_last(argv[:len(argv) - len(ros_args)]))
    if options.accel is not None and not options.coms:
        parser.error("--accel needs CoMs (X,Y,Z) to apply to")
    if not (options.coms or options.stance or options.watch or options.trajectory):
        parser.error("give CoMs (X,Y[,Z]), --trajectory FILE.yaml, --stance FILE.yaml or "
                     "--watch")
    if options.trajectory and options.coms:
        parser.error("give CoMs or --trajectory FILE.yaml, not both")
    if options.plot and not _have_matplotlib():
        print("equilibrium_query: --plot needs matplotlib (pip install matplotlib)",
              file=sys.stderr)
        return EXIT_USAGE
    try:
        stance = load_stance(options.stance) if options.stance else None
        options.trajectory_spec = (load_trajectory(options.trajectory)
                                   if options.trajectory else None)
    except ValueError as error:
        print(f"equilibrium_query: {error}", file=sys.stderr)
        return EXIT_USAGE
    rclpy.init(args=["equilibrium_query"] + ros_args)
    client = QueryClient(f"equilibrium_query_{time.time_ns() % 10**9}", options.node,
                         options.frame or (stance.frame_id if stance else None)
                         or _trajectory_frame(options) or "world",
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
    spec: TrajectorySpec | None = getattr(options, "trajectory_spec", None)
    if spec is not None:
        cloud = client.wait_result(client.send_trajectory(spec.coms, spec.accelerations),
                                   options.timeout)
        print(json.dumps(points_as_dicts(cloud)) if options.json else result_text(cloud))
    elif options.coms or stance is not None:
        coms = np.array(options.coms or [_probe(stance)], dtype=float)
        if options.coms and options.accel is not None:
            cloud = client.wait_result(client.send_trajectory(
                coms, np.tile(options.accel, (len(coms), 1))), options.timeout)
        else:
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
        shown = cloud if (options.coms or spec is not None) else None
        plot(options.plot, client, shown, stance, options.timeout,
             getattr(options, "accel", None), options.node)
    if options.watch:
        watch(client, options.json, options.count)
    return EXIT_OK


def _trajectory_frame(options) -> str | None:
    spec = getattr(options, "trajectory_spec", None)
    return spec.frame_id if spec is not None else None


def dynamic_region(client: QueryClient, server: str, contacts_poses: np.ndarray,
                   acceleration, height: float, timeout: float):
    """The CoMs at ``height`` [m] that balance ``acceleration`` [m/s^2] on the answering
    stance, computed here with the node's own parameters (its GetParameters service) and
    the core; pp when the node's method answers static equilibrium only. None when the
    node's parameters or the stance cannot be had."""
    from dataclasses import replace

    from rcl_interfaces.srv import GetParameters
    from rclpy.parameter import parameter_value_to_python

    from ..cache import default_builder
    from ..contacts import ContactSet
    from ..methods import METHODS
    from .conversions import contact_frames
    from .params import MODEL_PARAMETERS, NodeConfig

    service = client.create_client(GetParameters, f"{server}/get_parameters")
    try:
        if not service.wait_for_service(timeout_sec=timeout):
            return None
        names = sorted(MODEL_PARAMETERS)
        future = service.call_async(GetParameters.Request(names=names))
        deadline = time.monotonic() + timeout
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.01)
        if not future.done() or future.result() is None:
            return None
        values = {name: parameter_value_to_python(value)
                  for name, value in zip(names, future.result().values)}
    finally:
        client.destroy_client(service)
    config = NodeConfig(**values)
    settings = config.model_settings
    if not getattr(METHODS.get(settings.method), "answers_accelerations", False):
        settings = replace(settings, method="pp")
    points, normals, tangents = contact_frames(contacts_poses)
    stance = ContactSet(points, normals, config.friction_coefficient, config.mass, tangents,
                        config.gravity)
    return default_builder(stance, settings).support_polygon(acceleration=acceleration,
                                                             height=height)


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
         stance: StanceSpec | None, timeout: float, acceleration=None,
         server: str = "/" + NODE_NAME) -> None:
    """Draw the support polygon of the answering stance, its contacts and the CoMs
    coloured by verdict, top view, to ``path`` (PNG); with an ``acceleration``, also the
    region of CoMs at the first CoM's height that balance it."""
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
    region_note = ""
    if acceleration is not None and any(acceleration) and cloud is not None and len(
            cloud.points):
        poses = (contact_poses(stance.points, stance.normals, stance.tangents)
                 if stance is not None else client.latched_contacts.poses
                 if client.latched_contacts is not None else None)
        height = float(cloud.points["z"][0])
        region = None
        if poses is not None and math.isfinite(height):
            try:
                region = dynamic_region(client, server, poses, acceleration, height,
                                        min(timeout, 2.0))
            except Exception as error:  # noqa: BLE001 - a plot must still be written
                print(f"(no dynamic region: {type(error).__name__}: {error})",
                      file=sys.stderr)
        region_note = (f"; a = ({', '.join(f'{v:g}' for v in acceleration)}) m/s², "
                       f"z = {height:g} m")
        if region is not None and region.empty:
            region_note += ": no CoM balances it"
        elif region is not None and region.vertices.shape[0]:
            xy = region.vertices
            axes.fill(xy[:, 0], xy[:, 1], color="tab:orange", alpha=0.25,
                      label="region for the acceleration")
            axes.plot(*np.vstack([xy, xy[:1]]).T, color="tab:orange")
    if polygon is not None and polygon.polygon.points:
        xy = np.array([[p.x, p.y] for p in polygon.polygon.points])
        axes.fill(xy[:, 0], xy[:, 1], color="tab:blue", alpha=0.2,
                  label="support polygon (static)" if region_note else "support polygon")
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
    axes.set_title(title + region_note, fontsize="small" if region_note else None)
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
