"""An in-process fake rosbridge server that behaves like an Intera Sawyer, for transport tests.

:class:`FakeSawyerBridge` speaks the rosbridge v2 JSON protocol over a real websocket
(the ``websockets`` package's asyncio server, on its own event loop in a background
thread) on ``127.0.0.1``. It understands the client operations ``advertise``,
``unadvertise``, ``publish``, ``subscribe`` and ``unsubscribe``, and it:

* publishes ``sensor_msgs/JointState`` on the joint-state topic at ``rate_hz``, with
  ``head_pan`` and the arm joints ``right_j0`` ... ``right_j6`` in a shuffled order (as
  ``/robot/joint_states`` mixes the head in), and now and then a message that has none of
  the arm's joints (like a gripper's), which a client must ignore;
* moves its arm toward the positions of every position-mode (``mode`` 1)
  ``intera_core_msgs/JointCommand`` published on the joint-command topic, by at most
  ``max_step_rad`` per joint and update, so arrival takes a few updates; while
  :attr:`FakeSawyerBridge.stall` is set it records commands but ignores them;
* records every operation it receives (:attr:`FakeSawyerBridge.ops`) and counts the
  websocket connections it has seen open and close, so tests can wait on them with
  :meth:`FakeSawyerBridge.wait_for`.

Only what the transport needs is implemented: no services, fragments, compression, status
messages or type checking of messages beyond the joint command's fields.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import random
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from websockets.asyncio.server import ServerConnection, serve
from websockets.exceptions import ConnectionClosed

ARM_JOINTS = tuple(f"right_j{i}" for i in range(7))
STATE_JOINTS = ("head_pan", *ARM_JOINTS)
GRIPPER_JOINTS = ("right_gripper_l_finger_joint", "right_gripper_r_finger_joint")
POSITION_MODE = 1


class FakeSawyerBridge:
    """A fake rosbridge with a simulated Sawyer behind it (see the module docstring).

    Args:
        initial_q: the arm's joint angles (7,) [rad], ``right_j0`` first.
        port: TCP port to listen on; 0 picks a free one (read :attr:`port` after :meth:`start`).
        joint_state_topic, joint_command_topic: the Intera topics (those of ``RosbridgeParams``' defaults).
        rate_hz: joint-state publishing and motion update rate [Hz].
        max_step_rad: largest motion of one joint per update [rad].
        publish_states: False = never publish joint states (a rosbridge with no robot behind it).
        seed: of the shuffled joint-name order.

    Attributes:
        stall: True = ignore joint commands (a stuck or disabled arm); may be set at any time.
        publish_states: may be switched at any time.
    """

    def __init__(
        self,
        initial_q: np.ndarray,
        *,
        port: int = 0,
        joint_state_topic: str = "/robot/joint_states",
        joint_command_topic: str = "/robot/limb/right/joint_command",
        rate_hz: float = 100.0,
        max_step_rad: float = 0.02,
        publish_states: bool = True,
        seed: int = 7,
    ):
        self._requested_port = port
        self.joint_state_topic = joint_state_topic
        self.joint_command_topic = joint_command_topic
        self.period_s = 1.0 / rate_hz
        self.max_step_rad = max_step_rad
        self.publish_states = publish_states
        self.stall = False
        order = list(STATE_JOINTS)
        random.Random(seed).shuffle(order)
        self.state_order = tuple(order)
        self._cond = threading.Condition()
        self._q = {name: float(v) for name, v in zip(ARM_JOINTS, np.asarray(initial_q, dtype=float))}
        self._q["head_pan"] = 0.25
        self._target: dict[str, float] | None = None
        self._ops: list[dict[str, Any]] = []
        self._subscribers: dict[ServerConnection, dict[str, set[Any]]] = {}
        self.opened = 0
        self.closed = 0
        self.states_sent = 0
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self._thread: threading.Thread | None = None
        self._port: int | None = None
        self._failure: BaseException | None = None

    # -- control from the test thread -----------------------------------------------------
    def start(self, timeout_s: float = 5.0) -> FakeSawyerBridge:
        ready = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(ready,), name="fake-rosbridge", daemon=True)
        self._thread.start()
        if not ready.wait(timeout_s):
            raise RuntimeError("fake rosbridge did not start")
        if self._failure is not None:
            raise RuntimeError("fake rosbridge failed to start") from self._failure
        return self

    def stop(self, timeout_s: float = 5.0) -> None:
        if self._loop is not None and self._stop is not None and self._thread is not None and self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._stop.set)
            self._thread.join(timeout_s)
            if self._thread.is_alive():
                raise RuntimeError("fake rosbridge did not stop")
        if self._failure is not None:
            raise RuntimeError("fake rosbridge failed") from self._failure

    @property
    def port(self) -> int:
        assert self._port is not None, "start() first"
        return self._port

    @property
    def ops(self) -> list[dict[str, Any]]:
        """Every operation received, in order (decoded JSON)."""
        with self._cond:
            return list(self._ops)

    def received(self, op: str, topic: str | None = None) -> list[dict[str, Any]]:
        """The received operations ``op`` (on ``topic`` when given)."""
        return [m for m in self.ops if m.get("op") == op and (topic is None or m.get("topic") == topic)]

    @property
    def commands(self) -> list[dict[str, Any]]:
        """The ``msg`` of every publish on the joint-command topic."""
        return [m.get("msg", {}) for m in self.received("publish", self.joint_command_topic)]

    def arm_q(self) -> np.ndarray:
        """The simulated arm's joint angles (7,) [rad], ``right_j0`` first."""
        with self._cond:
            return np.array([self._q[n] for n in ARM_JOINTS])

    def set_arm_q(self, q: np.ndarray) -> None:
        """Move the arm instantly (as a hand-guided arm would) and forget any command."""
        with self._cond:
            self._q.update({n: float(v) for n, v in zip(ARM_JOINTS, q)})
            self._target = None

    def wait_for(self, predicate: Callable[[], bool], timeout_s: float = 2.0) -> bool:
        """Wait until ``predicate()`` (re-checked at every received operation, connection change and update) is true."""
        deadline = time.monotonic() + timeout_s
        with self._cond:
            while not predicate():
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return False
                self._cond.wait(min(remaining, 0.05))
            return True

    # -- the server, on its own event loop ------------------------------------------------
    def _run(self, ready: threading.Event) -> None:
        try:
            asyncio.run(self._main(ready))
        except BaseException as exc:  # reported by start() or visible in the test's failure
            self._failure = exc
            ready.set()

    async def _main(self, ready: threading.Event) -> None:
        self._loop = asyncio.get_running_loop()
        self._stop = asyncio.Event()
        async with serve(self._handle, "127.0.0.1", self._requested_port, compression=None) as server:
            self._port = server.sockets[0].getsockname()[1]
            ticker = asyncio.create_task(self._tick_forever())
            ready.set()
            await self._stop.wait()
            if ticker.done():
                ticker.result()  # re-raise a crash of the simulated arm (reported by stop())
            ticker.cancel()
        # leaving the context closed every connection and the listening socket

    async def _handle(self, connection: ServerConnection) -> None:
        with self._cond:
            self.opened += 1
            self._subscribers[connection] = {}
            self._cond.notify_all()
        try:
            # A client that drops without a close handshake (as a killed one does) ends
            # its connection here: that is normal, not an error of the fake robot.
            with contextlib.suppress(ConnectionClosed):
                async for raw in connection:
                    self._receive(connection, json.loads(raw))
        finally:
            with self._cond:
                self._subscribers.pop(connection, None)
                self.closed += 1
                self._cond.notify_all()

    def _receive(self, connection: ServerConnection, message: dict[str, Any]) -> None:
        with self._cond:
            self._ops.append(message)
            op, topic = message.get("op"), message.get("topic")
            subscriptions = self._subscribers.get(connection, {})
            if op == "subscribe":
                subscriptions.setdefault(topic, set()).add(message.get("id"))
            elif op == "unsubscribe":
                ids = subscriptions.get(topic, set())
                if message.get("id") is None:
                    ids.clear()
                else:
                    ids.discard(message.get("id"))
            elif op == "publish" and topic == self.joint_command_topic:
                self._command(message.get("msg", {}))
            self._cond.notify_all()

    def _command(self, msg: dict[str, Any]) -> None:
        names, position = list(msg.get("names", ())), list(msg.get("position", ()))
        if self.stall or msg.get("mode") != POSITION_MODE or len(names) != len(position):
            return
        target = {n: float(p) for n, p in zip(names, position) if n in ARM_JOINTS}
        self._target = (self._target or {}) | target

    def _step(self) -> None:
        if self._target is None:
            return
        for name, goal in self._target.items():
            self._q[name] += float(np.clip(goal - self._q[name], -self.max_step_rad, self.max_step_rad))

    async def _tick_forever(self) -> None:
        tick = 0
        while True:
            await asyncio.sleep(self.period_s)
            tick += 1
            with self._cond:
                self._step()
                if tick % 10 == 5:  # a message without the arm's joints now and then
                    names = list(GRIPPER_JOINTS)
                    positions = [0.02, 0.02]
                else:
                    names = list(self.state_order)
                    positions = [self._q[n] for n in names]
                publishing = self.publish_states
                receivers = [c for c, subs in self._subscribers.items() if subs.get(self.joint_state_topic)]
                self._cond.notify_all()
            if not publishing:
                continue
            now = time.time()
            state = {
                "header": {"seq": tick, "stamp": {"secs": int(now), "nsecs": int((now % 1) * 1e9)}, "frame_id": ""},
                "name": names,
                "position": positions,
                "velocity": [0.0] * len(names),
                "effort": [0.0] * len(names),
            }
            text = json.dumps({"op": "publish", "topic": self.joint_state_topic, "msg": state})
            for connection in receivers:
                # A client that has just gone: _handle drops its subscriptions.
                with contextlib.suppress(ConnectionClosed):
                    await connection.send(text)
            if receivers:
                with self._cond:
                    self.states_sent += 1
