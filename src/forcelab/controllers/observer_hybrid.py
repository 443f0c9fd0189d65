"""The observer baseline of Paper A: Method 1's control structure driven by the joint-torque
observer of reference [15] (`du-zhu-soft-sensor-force-position.txt`, Appendix III)."""

from __future__ import annotations

from dataclasses import dataclass

from forcelab.config import POSITIVE, param
from forcelab.controllers.decentralized_hybrid import DecentralizedHybrid, HybridGains
from forcelab.estimators import JointTorqueObserver


@dataclass(frozen=True)
class HybridObserverGains(HybridGains):
    """Method 1's subsystem gains and the observer's."""

    bandwidth: float = param(400.0, "1/s", "observer gain l_i = 1/(a_i M_i0), Appendix III",
                             check=POSITIVE)


class DecentralizedHybridObserver(DecentralizedHybrid):
    """Baseline "Reference [15]" of Table 1: Method 1's subsystems (Eq. (5), ``ĥ`` adapted
    by Eq. (6-b, e, f)) with ``F̂_cj`` from :class:`~forcelab.estimators.JointTorqueObserver`
    (``F̂ = J^{-T} τ̂_c``), which integrates the command applied over the last interval.

    The controller of [15] is not given in the paper; driving Method 1's structure with the
    observer's estimate makes the comparison isolate the force estimate (SPEC, Paper A).

    Parameters
    ----------
    robot : RobotModel
        Nominal model: ``fk`` and ``J`` for Method 1's structure, ``M(q)``, ``C``, ``g`` for
        the observer.
    gains : HybridObserverGains
        Method 1's subsystem gains and the observer gain ``l_i`` [1/s] (``bandwidth``).
    force_axes : sequence of int, keyword-only
        Force-controlled task directions; the others are motion-controlled.
    """

    def __init__(self, robot, gains: HybridObserverGains = HybridObserverGains(), *,
                 force_axes):
        self.observer = JointTorqueObserver(robot, gains.bandwidth)
        self.observers = (self.observer,)
        super().__init__(robot, gains, force_axes=force_axes)

    def _external_estimates(self, t, meas, J, dt):
        return self.observer.observe(meas.q, meas.v, dt, J)
