"""How the node subscribes ``~/contacts`` so that every reliable publisher is matched
without a QoS warning on either side, and a restarted node still gets a latched stance.

DDS matches a volatile subscription with volatile and transient-local publishers, but
sends the sample a transient-local publisher stored before the match (what a restarted
node needs) only to a transient-local subscription; and a transient-local subscription
is *incompatible* with a volatile publisher, which then logs "New subscription discovered
... requesting incompatible QoS ... DURABILITY" (rclpy's default, e.g. in
``ros2 topic pub``) though the stance does arrive through the other subscription.

So the node keeps:

- one volatile, reliable subscription, always: every reliable publisher matches it;
- one transient-local, reliable subscription only while the ROS graph shows a
  transient-local publisher on the topic, and none otherwise, so a volatile publisher
  never meets an incompatible subscription.

The graph is looked at when it can have changed for us, not on a clock: every reliable
publisher of the topic, of either durability, matches the volatile subscription, so its
"matched" event (a publisher came or went) is the moment to look. The graph cache and the
match come from the same DDS discovery but are not ordered; when the graph does not yet
show as many reliable publishers as the subscription has matched, the look is repeated
(every ``RECHECK_PERIOD``) until it does. An idle node so spends no CPU on the graph (a look
costs ~80 us: 0.8 ms/s when it was polled at 10 Hz).

A sample of a transient-local publisher then comes through both subscriptions; the engine
drops the second copy (engine.TwinFilter). One case still warns: volatile and transient-
local publishers on the same stance topic at the same time (two stance sources, which
fight anyway); the node stays silent, the volatile publisher warns.
"""
from __future__ import annotations

import time

from geometry_msgs.msg import PoseArray
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

from .qos import latched_qos, stream_qos

#: [s] after a publisher came or went, how often the graph is looked at again while it
#: disagrees with the matched count, for at most RECHECK_TIMEOUT after the event (a
#: publisher whose other QoS policies do not match would keep them apart for ever)
RECHECK_PERIOD = 0.05
RECHECK_TIMEOUT = 5.0


class ContactsInput:
    """The ``~/contacts`` subscriptions of ``node``.

    Args:
        node: the node that owns them.
        depth: history depth of both.
        on_contacts: ``on_contacts(data, source)`` with the serialized PoseArray and
            ``"live"`` (volatile subscription) or ``"latched"`` (transient local).
        on_incompatible: called with the rclpy event when a publisher is incompatible
            with the volatile subscription (best effort: it is, with every subscription).
    """

    def __init__(self, node: Node, depth: int, on_contacts, on_incompatible):
        self._node, self._depth, self._on_contacts = node, depth, on_contacts
        self.live = node.create_subscription(
            PoseArray, "~/contacts", lambda data: on_contacts(data, "live"),
            stream_qos(depth), raw=True,
            event_callbacks=SubscriptionEventCallbacks(incompatible_qos=on_incompatible,
                                                       matched=self._on_matched))
        self.topic = self.live.topic_name  # resolved: namespace and remapping applied
        self.latched = None
        self.looks = 0  # graph looks so far (a test and a benchmark read it)
        # a one-shot timer, armed only while the graph disagrees with the matched count
        self._recheck = node.create_timer(RECHECK_PERIOD, self.follow_graph)
        self._recheck.cancel()
        self._recheck_until = 0.0  # [s, monotonic]
        self._on_matched(None)  # publishers discovered before the subscription's events

    def transient_local_publishers(self) -> int:
        """Reliable transient-local publishers of the topic the graph shows now."""
        return self._look()[0]

    def _look(self) -> tuple[int, int]:
        """(reliable transient-local, reliable) publishers of the topic in the graph."""
        self.looks += 1
        reliable = [info.qos_profile.durability
                    for info in self._node.get_publishers_info_by_topic(self.topic)
                    if info.qos_profile.reliability == ReliabilityPolicy.RELIABLE]
        return reliable.count(DurabilityPolicy.TRANSIENT_LOCAL), len(reliable)

    def _on_matched(self, _info) -> None:
        """A reliable publisher came or went (the volatile subscription's matched event):
        follow the graph now, and again until it agrees with the match."""
        self._recheck_until = time.monotonic() + RECHECK_TIMEOUT
        self.follow_graph()

    def follow_graph(self) -> None:
        """Create or destroy the transient-local subscription to match the graph; look
        again later while the graph shows another number of reliable publishers than the
        volatile subscription has matched (one of the two is behind)."""
        transient_local, reliable = self._look()
        wanted = transient_local > 0
        if wanted and self.latched is None:
            self.latched = self._node.create_subscription(
                PoseArray, "~/contacts", lambda data: self._on_contacts(data, "latched"),
                latched_qos(self._depth), raw=True,
                # a volatile publisher that shows up meanwhile is incompatible with it,
                # and matched by the volatile subscription: not worth a warning
                event_callbacks=SubscriptionEventCallbacks(incompatible_qos=lambda e: None))
        elif not wanted and self.latched is not None:
            self._node.destroy_subscription(self.latched)
            self.latched = None
        agrees = reliable == self.live.get_publisher_count()
        if agrees or time.monotonic() >= self._recheck_until:
            self._recheck.cancel()
        elif self._recheck.is_canceled():
            self._recheck.reset()
