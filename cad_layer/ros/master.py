"""A restarted roscore forgets every node; rospy never registers again by itself, so a node would
stay up and hear nothing. MasterWatch notices a new master (its /run_id changes) and registers
this process's publications, subscriptions and services with it again."""

from __future__ import annotations

import threading

import rosgraph
import rospy
from rospy.impl.registration import (
    Registration,
    RegManager,
    get_registration_listeners,
    get_service_manager,
    get_topic_manager,
)


def register_again() -> int:
    """Tells the current master about every publication, subscription and service of this process,
    as rospy did at start (through its RegManager, which also connects to the publishers the master
    names). Returns how many registrations were made."""
    managers = [listener for listener in get_registration_listeners().listeners if isinstance(listener, RegManager)]
    if not managers:
        raise RuntimeError("rospy has no registration manager (node not initialised?)")
    manager, count = managers[0], 0
    for topic, data_type in get_topic_manager().get_publications():
        manager.reg_added(topic, data_type, Registration.PUB)
        count += 1
    for topic, data_type in get_topic_manager().get_subscriptions():
        manager.reg_added(topic, data_type, Registration.SUB)
        count += 1
    for service, uri in get_service_manager().get_services():
        manager.reg_added(service, uri, Registration.SRV)
        count += 1
    return count


class MasterWatch:
    """Polls the master every `period` s on its own thread (a hung master must not stall inference)."""

    def __init__(self, name: str, period: float = 1.0):
        self.name, self.period = name, period
        self.master = rosgraph.Master(rospy.get_name())
        self.run_id = self._run_id()
        self.lost = False
        self.restarts = 0
        self._thread = threading.Thread(target=self._loop, name="master_watch", daemon=True)
        self._thread.start()

    def _run_id(self) -> str | None:
        try:
            return str(self.master.getParam("/run_id"))
        except Exception:  # refused, timed out, or a master without /run_id: unreachable for us
            return None

    def _loop(self) -> None:
        while not rospy.core.is_shutdown_requested():
            rospy.rostime.wallsleep(self.period)
            self.check()

    def check(self) -> None:
        run_id = self._run_id()
        if run_id is None:
            if not self.lost:
                rospy.logerr("%s: roscore unreachable at %s: publishing on, waiting for it to return",
                             self.name, rosgraph.get_master_uri())  # fmt: skip
            self.lost = True
            return
        if run_id != self.run_id:
            try:
                count = register_again()
            except Exception as error:  # rospy internals changed: say so, keep running
                rospy.logerr("%s: roscore restarted but registering again failed: %r", self.name, error)
                return
            self.restarts += 1
            rospy.logwarn("%s: roscore restarted (run_id %s): %d topics and services registered again",
                          self.name, run_id, count)  # fmt: skip
        elif self.lost:
            rospy.loginfo("%s: roscore reachable again", self.name)
        self.run_id, self.lost = run_id, False
