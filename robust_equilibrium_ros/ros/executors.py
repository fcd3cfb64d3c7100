"""The executor and spin loop that the node and its clients run (one place, so both
ends spin the same way)."""
from __future__ import annotations

import threading

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

def make_executor(kind: str = "single_threaded", context=None):
    """``single_threaded`` (rclpy's default) or ``events`` (EventsExecutor, Jazzy): the
    values of the ``executor`` parameter (params.EXECUTORS)."""
    if kind == "events":
        from rclpy.experimental import EventsExecutor
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def spin(executor, context=None, stop=lambda: False) -> None:
    """Run callbacks until the context shuts down or ``stop()`` is true.

    A ``spin_once`` loop rather than ``executor.spin()``: measured on Jazzy (rclpy 7.1),
    ``EventsExecutor.spin()`` delivered no message at all, and the timeout bounds how long
    a stop request waits (0.25 s).
    """
    context = context or rclpy.get_default_context()
    try:
        while context.ok() and not stop():
            executor.spin_once(timeout_sec=0.25)
    except ExternalShutdownException:
        pass


def spin_in_background(node, kind: str = "single_threaded"):
    """Spin ``node`` with a new executor of ``kind`` in a daemon thread (:func:`spin`);
    returns (executor, thread). ``rclpy.try_shutdown()`` ends the loop within 0.25 s."""
    executor = make_executor(kind)
    executor.add_node(node)
    thread = threading.Thread(target=spin, args=(executor,), daemon=True)
    thread.start()
    return executor, thread
