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
  transient-local publisher whose stored stance it has not been offered yet: from the
  moment such a publisher shows up until ``HISTORY_WAIT`` after the subscription has
  matched every transient-local publisher (DDS sends a publisher's stored samples right
  after the match), and none otherwise, so a volatile publisher never meets an
  incompatible subscription, and a stance of a transient-local publisher comes through
  one subscription, not two, once its history is in.

The graph is looked at when it can have changed for us, not on a clock: every reliable
publisher of the topic, of either durability, matches the volatile subscription, so its
"matched" event (a publisher came or went) is the moment to look. The graph cache and the
match come from the same DDS discovery but are not ordered; when the graph does not yet
show as many reliable publishers as the subscription has matched, the look is repeated
(every ``RECHECK_PERIOD``) until it does. An idle node so spends no CPU on the graph (a look
costs ~80 us: 0.8 ms/s when it was polled at 10 Hz).

While both exist, a sample of a transient-local publisher comes through both
subscriptions; the engine drops the second copy (engine.TwinFilter). Kept for good, that
copy cost the node a second callback per stance, run before a query sent right after the
stance (its dispatch and callback: 33-65 us of that query's wait, mean), and the
publisher a second reader to write to (benchmarks/results/node_stance_rtt.md). A new transient-local publisher (another gid)
brings the subscription back; the other publishers' stored stances then come again too,
and are dropped (a message among the last ``RECENT_MESSAGES`` taken that is not the
twin of a live one). One case still warns: volatile
and transient-local publishers on the same stance topic at the same time (two stance
sources, which fight anyway); the node stays silent, the volatile publisher warns.
"""
from __future__ import annotations

import time

from geometry_msgs.msg import PoseArray
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

from .engine import TWIN_WINDOW
from .qos import latched_qos, stream_qos

#: [s] after a publisher came or went, how often the graph is looked at again while it
#: disagrees with the matched count, for at most RECHECK_TIMEOUT after the event (a
#: publisher whose other QoS policies do not match would keep them apart for ever)
RECHECK_PERIOD = 0.05
RECHECK_TIMEOUT = 5.0
#: [s] the transient-local subscription stays this long after it has matched every
#: transient-local publisher of the graph (their stored stances come right after the match)
HISTORY_WAIT = 2.0
#: stance messages remembered (both subscriptions): a stored stance that comes again
#: through the transient-local subscription is dropped
RECENT_MESSAGES = 64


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
        # the last RECENT_MESSAGES stance messages taken: (subscription, [s, monotonic])
        self._recent: dict[bytes, tuple[str, float]] = {}
        self.live = node.create_subscription(
            PoseArray, "~/contacts", self._on_live,
            stream_qos(depth), raw=True,
            event_callbacks=SubscriptionEventCallbacks(incompatible_qos=on_incompatible,
                                                       matched=self._on_matched))
        self.topic = self.live.topic_name  # resolved: namespace and remapping applied
        self.latched = None
        # gids of the transient-local publishers whose stored stances the transient-local
        # subscription has been offered (it matched them HISTORY_WAIT before it went)
        self._offered: frozenset = frozenset()
        self._matched_since: float | None = None  # [s, monotonic] it matched them all
        self.looks = 0  # graph looks so far (a test and a benchmark read it)
        # a one-shot timer, armed only while the graph disagrees with the matched count
        # or the transient-local subscription waits for its publishers' stored stances
        self._recheck = node.create_timer(RECHECK_PERIOD, self.follow_graph)
        self._recheck.cancel()
        self._recheck_until = 0.0  # [s, monotonic]
        self._on_matched(None)  # publishers discovered before the subscription's events

    def _remember(self, data: bytes, source: str) -> None:
        recent = self._recent
        recent.pop(data, None)
        if len(recent) >= RECENT_MESSAGES:
            del recent[next(iter(recent))]
        recent[data] = (source, time.monotonic())

    def _on_live(self, data: bytes) -> None:
        self._remember(data, "live")
        self._on_contacts(data, "live")

    def _on_latched(self, data: bytes) -> None:
        """A stored or live sample of a transient-local publisher. A message already
        taken, other than the twin of a live one (which the engine pairs and counts:
        engine.TwinFilter), goes no further: the subscription came back for a new
        publisher, and the others' stored stances come again."""
        seen = self._recent.get(data)
        if seen is not None and (seen[0] == "latched"
                                 or time.monotonic() - seen[1] > TWIN_WINDOW):
            return
        self._remember(data, "latched")
        self._on_contacts(data, "latched")

    def transient_local_publishers(self) -> int:
        """Reliable transient-local publishers of the topic the graph shows now."""
        return len(self._look()[0])

    def _look(self) -> tuple[frozenset, int]:
        """(the gids of the reliable transient-local publishers, the number of reliable
        publishers) of the topic in the graph."""
        self.looks += 1
        reliable = [info for info in self._node.get_publishers_info_by_topic(self.topic)
                    if info.qos_profile.reliability == ReliabilityPolicy.RELIABLE]
        return frozenset(bytes(info.endpoint_gid) for info in reliable
                         if info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                         ), len(reliable)

    def _on_matched(self, _info) -> None:
        """A reliable publisher came or went (the volatile subscription's matched event):
        follow the graph now, and again until it agrees with the match."""
        self._recheck_until = time.monotonic() + RECHECK_TIMEOUT
        self.follow_graph()

    def follow_graph(self) -> None:
        """Create or destroy the transient-local subscription to match the graph (a
        transient-local publisher not yet offered to it: create; all of them matched
        ``HISTORY_WAIT`` ago, or none left: destroy); look again later while the graph
        shows another number of reliable publishers than the volatile subscription has
        matched (one of the two is behind), or while the transient-local subscription
        waits for its publishers' stored stances."""
        transient_local, reliable = self._look()
        self._offered &= transient_local  # a publisher gone is forgotten
        if transient_local - self._offered and self.latched is None:
            self.latched = self._node.create_subscription(
                PoseArray, "~/contacts", self._on_latched,
                latched_qos(self._depth), raw=True,
                # a volatile publisher that shows up meanwhile is incompatible with it,
                # and matched by the volatile subscription: not worth a warning
                event_callbacks=SubscriptionEventCallbacks(incompatible_qos=lambda e: None))
            self._matched_since = None
        if self.latched is not None and self._history_in(transient_local):
            self._offered |= transient_local
            self._node.destroy_subscription(self.latched)
            self.latched = None
        agrees = reliable == self.live.get_publisher_count()
        # (a transient-local subscription that never matches them all within the
        # RECHECK_TIMEOUT stays, as it always did: its copies are dropped)
        if (agrees and self.latched is None) or time.monotonic() >= self._recheck_until:
            self._recheck.cancel()
        elif self._recheck.is_canceled():
            self._recheck.reset()

    def _history_in(self, transient_local: frozenset) -> bool:
        """Whether the transient-local subscription has had the stored stances of the
        ``transient_local`` publishers (or there are none left to have)."""
        if not transient_local:
            return True
        if self.latched.get_publisher_count() < len(transient_local):
            self._matched_since = None  # not every one matched yet (or a new one came)
            return False
        now = time.monotonic()
        if self._matched_since is None:  # looks go on until HISTORY_WAIT is over
            self._matched_since = now
            self._recheck_until = max(self._recheck_until,
                                      now + HISTORY_WAIT + 2 * RECHECK_PERIOD)
        return now - self._matched_since >= HISTORY_WAIT
