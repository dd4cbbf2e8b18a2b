"""The navigator as a managed (lifecycle) node, started as a process over loopback (real
rclpy): configure / activate / deactivate / cleanup (inactive publishes zero, activate resumes),
run-time parameters (a speed limit taken, bad values refused with a reason) and /diagnostics.
Sim time is stepped by the test (see test_robot_nodes.py), so nothing depends on timing."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("rclpy", reason="ROS 2 Jazzy wheels (ros-jazzy-*) are not installed")

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter

from nav_core_robot.testing import NodeProcess, Peer, next_domain_id
from test_robot_nodes import (
    STRAIGHT_PATH,
    WAIT,
    NavigatorHarness,
    _assert_driving,
    _nav_params,
    corridor_scan,
)

pytestmark = pytest.mark.ros

MOVING = (0.8, 0.0)  # odometry velocity: DWA's window then allows more than the test limit
LIMIT = 0.1  # [m/s]


class Managed:
    """The lifecycle and parameter services of the navigator, called from the test's peer."""

    def __init__(self, peer: Peer, nav: NodeProcess) -> None:
        node = peer.node
        self.peer, self.nav = peer, nav
        self.change = node.create_client(ChangeState, "/navigator/change_state")
        self.get = node.create_client(GetState, "/navigator/get_state")
        self.params = node.create_client(SetParameters, "/navigator/set_parameters")
        self.diagnostics: list[DiagnosticStatus] = []
        self.connected: list[Any] = []  # clients whose reply path is matched
        node.create_subscription(
            DiagnosticArray, "/diagnostics", lambda m: self.diagnostics.extend(m.status), 50
        )

    def _call(self, client: Any, request: Any) -> Any:
        if client not in self.connected:
            # A request that changes nothing: an unknown transition label, no parameters.
            probe = {
                self.change: ChangeState.Request(transition=Transition(label="no_such_label")),
                self.get: GetState.Request(),
                self.params: SetParameters.Request(),
            }[client]
            connected = self.peer.connect_service(client, probe)
            assert connected, f"{client.srv_name} not answering:\n{self.nav.log()}"
            self.connected.append(client)
        future = client.call_async(request)
        assert self.peer.spin_until(future.done, timeout=WAIT), self.nav.log()
        return future.result()

    def transition(self, transition: int) -> None:
        result = self._call(self.change, ChangeState.Request(transition=Transition(id=transition)))
        assert result.success, f"transition {transition} failed:\n{self.nav.log()}"

    def state(self) -> int:
        return int(self._call(self.get, GetState.Request()).current_state.id)

    def set(self, name: str, value: Any) -> tuple[bool, str]:
        message = Parameter(name, value=value).to_parameter_msg()
        request = SetParameters.Request(parameters=[message])
        (result,) = self._call(self.params, request).results
        return bool(result.successful), str(result.reason)


def _drive(harness: NavigatorHarness, scan: Any, steps: int) -> list[tuple[float, float]]:
    """``steps`` ticks with a fresh scan and moving odometry; the commands, each driving."""
    cmds = []
    for _ in range(steps):
        cmd, status = harness.tick(scan, velocity=MOVING)
        assert status is not None
        assert status["state"] == "driving", status
        assert cmd is not None
        cmds.append(cmd)
    return cmds


def _inactive(harness: NavigatorHarness, scan: Any, steps: int) -> None:
    for _ in range(steps):
        harness.send_path(STRAIGHT_PATH)
        cmd, status = harness.tick(scan, velocity=MOVING)
        assert status is not None
        assert status["state"] == "inactive", status
        assert cmd == (0.0, 0.0)


def test_lifecycle_transitions_and_run_time_parameters(tmp_path: Path) -> None:
    domain = next_domain_id()
    nav = NodeProcess("navigator", _nav_params(autostart=False), domain_id=domain, workdir=tmp_path)
    scan = corridor_scan()
    try:
        with Peer(domain) as peer:
            harness = NavigatorHarness(peer)
            managed = Managed(peer, nav)
            assert managed.state() == State.PRIMARY_STATE_UNCONFIGURED
            ok, reason = managed.set("speed_limit", 0.3)  # unconfigured: anything, read later
            assert ok, reason

            managed.transition(Transition.TRANSITION_CONFIGURE)
            assert managed.state() == State.PRIMARY_STATE_INACTIVE
            harness.wait_for_navigator(nav)
            _inactive(harness, scan, 5)  # a path and good inputs, yet zero: not active

            managed.transition(Transition.TRANSITION_ACTIVATE)
            harness.warm_up(scan, STRAIGHT_PATH, nav)
            _, status = harness.tick(scan, velocity=MOVING)
            _assert_driving(status, nav)
            fast = _drive(harness, scan, 5)
            assert max(v for v, _ in fast) <= 0.3 + 1e-9  # the limit set before configure
            assert max(v for v, _ in fast) > LIMIT  # what the limit below has to cut

            ok, reason = managed.set("speed_limit", LIMIT)
            assert ok, reason
            slow = _drive(harness, scan, 5)
            assert all(0.0 < v <= LIMIT + 1e-9 for v, _ in slow), slow

            ok, reason = managed.set("speed_limit", -1.0)
            assert not ok
            assert "speed_limit" in reason or "range" in reason, reason
            ok, reason = managed.set("supervisor_params", str(tmp_path / "missing.yaml"))
            assert not ok
            assert "the supervisor in use is kept" in reason, reason
            ok, reason = managed.set("policy", "e2td3")
            assert not ok
            assert "read at configure" in reason, reason
            assert all(0.0 < v <= LIMIT + 1e-9 for v, _ in _drive(harness, scan, 3))

            managed.transition(Transition.TRANSITION_DEACTIVATE)
            assert managed.state() == State.PRIMARY_STATE_INACTIVE
            _inactive(harness, scan, 5)

            managed.transition(Transition.TRANSITION_ACTIVATE)  # resumes the same path
            harness.warm_up(scan, STRAIGHT_PATH, nav)
            assert all(v > 0.0 for v, _ in _drive(harness, scan, 3))

            managed.transition(Transition.TRANSITION_DEACTIVATE)
            managed.transition(Transition.TRANSITION_CLEANUP)
            assert managed.state() == State.PRIMARY_STATE_UNCONFIGURED
            assert nav.alive(), nav.log()
    finally:
        nav.stop()


def test_diagnostics_report_the_input_checks(tmp_path: Path) -> None:
    domain = next_domain_id()
    nav = NodeProcess("navigator", _nav_params(), domain_id=domain, workdir=tmp_path)
    scan = corridor_scan()
    try:
        with Peer(domain) as peer:
            harness = NavigatorHarness(peer)
            managed = Managed(peer, nav)
            harness.wait_for_navigator(nav)
            assert managed.state() == State.PRIMARY_STATE_ACTIVE  # autostart
            harness.warm_up(scan, STRAIGHT_PATH, nav)
            _drive(harness, scan, 2)
            assert peer.spin_until(lambda: bool(managed.diagnostics), timeout=WAIT)
            healthy = managed.diagnostics[-1]
            assert healthy.name == "navigator: inputs"
            assert (healthy.level, healthy.message) == (DiagnosticStatus.OK, "inputs ok")
            for _ in range(3):  # no scan for three periods: stale, the robot is stopped
                cmd, _status = harness.tick(None, velocity=MOVING)
            assert cmd == (0.0, 0.0)

            def stopped() -> bool:  # (the diagnostics may come a moment after the status)
                return managed.diagnostics[-1].level == DiagnosticStatus.ERROR

            assert peer.spin_until(stopped, timeout=WAIT), managed.diagnostics[-1]
            stale = managed.diagnostics[-1]
            assert "scan is stale" in stale.message
            assert {kv.key for kv in stale.values} >= {"scan_age_s", "valid_beam_fraction"}
    finally:
        nav.stop()
