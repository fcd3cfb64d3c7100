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
  transient-local publisher on the topic (checked every ``GRAPH_PERIOD``), and none
  otherwise, so a volatile publisher never meets an incompatible subscription.

A sample of a transient-local publisher then comes through both subscriptions; the engine
drops the second copy (engine.TwinFilter). One case still warns: volatile and transient-
local publishers on the same stance topic at the same time (two stance sources, which
fight anyway); the node stays silent, the volatile publisher warns.
"""
from __future__ import annotations

from geometry_msgs.msg import PoseArray
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

from .qos import latched_qos, stream_qos

#: [s] how often the publishers of ~/contacts are looked at: one look costs ~40 us
#: (median, p99 ~70 us, measured with this node and one client), 0.04 % of a core, and
#: delays a query that arrives meanwhile by that much at most
GRAPH_PERIOD = 0.1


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
            event_callbacks=SubscriptionEventCallbacks(incompatible_qos=on_incompatible))
        self.topic = self.live.topic_name  # resolved: namespace and remapping applied
        self.latched = None
        node.create_timer(GRAPH_PERIOD, self.follow_graph)
        self.follow_graph()

    def transient_local_publishers(self) -> int:
        """Reliable transient-local publishers of the topic the graph shows now."""
        return sum(1 for info in self._node.get_publishers_info_by_topic(self.topic)
                   if info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                   and info.qos_profile.reliability == ReliabilityPolicy.RELIABLE)

    def follow_graph(self) -> None:
        """Create or destroy the transient-local subscription to match the graph."""
        wanted = self.transient_local_publishers() > 0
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
