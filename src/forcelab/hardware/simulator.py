"""franky-sim, the FR3 simulator that speaks libfranka's network protocol, in its own process.

``pylibfranka`` holds the GIL while it connects, so a simulator in the client's own process
deadlocks the connection (``docs/hardware.md``): :class:`FrankySim` starts franky-sim's
MuJoCo server in a child process (``multiprocessing``'s *spawn*: no state of the parent is
inherited), optionally with a table added to its scene, and stops it on exit. The contact
force between the robot and the table is read **on the server side**, after every 1 ms
physics step (franky-sim's post-step callback, MuJoCo's ``mj_contactForce``): the true
signal a test grades the loop by, which the client never sees. It is sent back on request
(:meth:`FrankySim.contact`) through a pipe.

Needs the ``franka`` extra (``pip install forcelab[franka]``): franky-sim is imported in the
child only.
"""

from __future__ import annotations

import multiprocessing as mp
import time
from dataclasses import dataclass

import numpy as np

HOST = "127.0.0.1"
#: The TCP's offset from the hand's frame (libfranka's default ``F_T_EE``) [m].
TCP_OFFSET = 0.1034
#: How long the child may take to build the scene and bind its sockets [s].
START_TIMEOUT = 60.0


@dataclass(frozen=True)
class Table:
    """A box whose top face is at height ``top`` [m], centred under ``(x, y)``, ``size``
    half-extents [m]; ``solref``/``solimp``: MuJoCo's contact parameters for it (its own
    defaults where empty); ``friction``: its sliding, torsional and rolling coefficients,
    which win over the fingers' (MuJoCo ``priority``: else the larger, the pads' 1.0, would
    act)."""

    top: float
    x: float = 0.45
    y: float = 0.0
    size: tuple = (0.3, 0.3, 0.05)
    solref: str = ""
    solimp: str = ""
    friction: str = "0.1 0.005 0.0001"


def _serve(conn, q0, table, tool, realtime):     # the child process
    import xml.etree.ElementTree as ET

    import mujoco
    from franky_sim import SimulationServer
    from franky_sim.mujoco_simulator import MujocoSimulator

    record = {"t": [], "f": [], "n": []}
    with MujocoSimulator() as sim:
        robot = sim.add_robot(initial_q=tuple(q0)) if q0 is not None else sim.add_robot()
        if table is not None:
            sx, sy, sz = table.size
            attrs = dict(name="forcelab_table", type="box", size=f"{sx} {sy} {sz}",
                         pos=f"{table.x} {table.y} {table.top - sz}", rgba="0.6 0.5 0.4 1",
                         friction=table.friction, priority="1")   # its friction wins
            if table.solref:
                attrs["solref"] = table.solref
            if table.solimp:
                attrs["solimp"] = table.solimp
            ET.SubElement(sim.worldbody, "geom", **attrs)
        if tool:
            hand = next(b for b in sim.worldbody.iter("body") if b.get("name") == "robot0_hand")
            ET.SubElement(hand, "geom", name="forcelab_tool", type="sphere", size=f"{tool}",
                          pos=f"0 0 {TCP_OFFSET}", rgba="0.8 0.2 0.2 1")
        with SimulationServer(sim, hostname_candidates=[HOST]) as server:
            tid = (mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_GEOM, "forcelab_table")
                   if table is not None else -1)
            buf = np.zeros(6)
            steps = [0]

            def contact(s):
                m, d = s.model, s.data
                f = np.zeros(3)
                touching = 0
                for i in range(d.ncon):
                    c = d.contact[i]
                    if tid < 0 or (c.geom1 != tid and c.geom2 != tid):
                        continue
                    mujoco.mj_contactForce(m, d, i, buf)
                    fw = c.frame.reshape(3, 3).T @ buf[:3]   # world frame, on geom1 by geom2
                    f += -fw if c.geom1 == tid else fw          # on the table, by the robot
                    touching += 1
                steps[0] += 1
                record["t"].append(steps[0] * 1e-3)
                record["f"].append(f)
                record["n"].append(touching)

            sim.register_post_step_callback(contact)
            server.run_async(realtime)
            conn.send(("ready", robot.initial_q))
            while True:
                if not conn.poll(0.05):
                    continue
                msg = conn.recv()
                if msg == "contact":
                    k = len(record["t"])
                    conn.send((np.array(record["t"][:k]), np.array(record["f"][:k]).reshape(-1, 3),
                               np.array(record["n"][:k])))
                elif msg == "clear":
                    for v in record.values():
                        v.clear()
                    conn.send("cleared")
                elif msg == "stop":
                    break
            server.running = False
    conn.send("stopped")


class FrankySim:
    """franky-sim serving one FR3 on ``127.0.0.1`` from a child process (a context manager).

    ``q0``: the arm's start pose (franky-sim's default without); ``table``: a :class:`Table`
    added to the scene; ``tool``: the radius [m] of a sphere centred on the TCP, added to
    the hand as a press tool (0: none; the hand's inertia is stated explicitly in franky-sim's
    MJCF, so the geom adds no mass); without it the fingers' small pad boxes touch the table
    one corner at a time and MuJoCo's contact force drops to zero on about 17 % of the
    steps (measured while pressing 10 N); ``realtime``: franky-sim's pacing (``True``: at most wall-clock
    1 kHz; it is slower on a loaded machine). ``ip`` is the address to connect to.
    """

    def __init__(self, q0=None, table: Table | None = None, tool: float = 0.0,
                 realtime: bool = True):
        self.q0 = None if q0 is None else tuple(float(v) for v in q0)
        self.table, self.tool, self.realtime = table, float(tool), realtime
        self.ip = HOST
        self._proc = self._conn = None

    def __enter__(self) -> FrankySim:
        try:
            import franky_sim  # noqa: F401  (fail here, in the parent, with the reason)
        except ImportError as exc:
            raise ImportError("franky-sim is not installed: pip install forcelab[franka]") from exc
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_serve, args=(child, self.q0, self.table, self.tool,
                                                           self.realtime),
                                 daemon=True)
        self._proc.start()
        t0 = time.monotonic()
        while not self._conn.poll(0.1):
            if not self._proc.is_alive():
                raise RuntimeError(f"franky-sim exited at start (exit code {self._proc.exitcode})")
            if time.monotonic() - t0 > START_TIMEOUT:
                self.__exit__(None, None, None)
                raise RuntimeError(f"franky-sim did not start within {START_TIMEOUT:.0f} s")
        _, self.initial_q = self._conn.recv()
        return self

    def contact(self):
        """``(t, f, touching)``: per physics step since the start (or the last :meth:`clear`),
        the server's step time [s] (1 ms steps), the total force the robot exerts on the
        table (world frame, (n, 3) [N]) and the number of contacts."""
        self._conn.send("contact")
        return self._conn.recv()

    def clear(self) -> None:
        """Forget the contact record so far."""
        self._conn.send("clear")
        self._conn.recv()

    def __exit__(self, *exc) -> None:
        if self._proc is None:
            return
        try:
            if self._proc.is_alive():
                self._conn.send("stop")
                if self._conn.poll(10.0):
                    self._conn.recv()
        except (BrokenPipeError, EOFError, OSError):
            pass
        self._proc.join(10.0)
        if self._proc.is_alive():
            self._proc.terminate()
            self._proc.join(5.0)
        self._proc = None
