"""Ready-made n-DOF friction systems (``from stickslip.models import spring_block_chain``)."""

from __future__ import annotations

import numpy as np

from ._runner import check_count
from .friction import Coulomb
from .model import _real
from .system import Contact, System

__all__ = ["spring_block_chain"]


def spring_block_chain(n_blocks: int, coupling: float = 1.0, leaf: float = 0.2,
                       mass: float = 1.0, driver_speed: float = 0.01, static: float = 1.0,
                       kinetic: float = 0.8, damping: float = 0.0) -> System:
    """The Burridge-Knopoff chain (Burridge & Knopoff, BSSA 57 (1967) 341).

    n_blocks blocks of mass ``mass`` on a rough floor, neighbours joined by springs
    ``coupling`` (free ends), each pulled by a leaf spring ``leaf`` from a driver plate that
    moves at ``driver_speed``; Coulomb friction with ``static`` > ``kinetic`` against the
    floor, viscous ``damping`` on each block.  In the plate's frame (q_i = x_i - V t)

        m q_i'' + c q_i' + k_c (2 q_i - q_{i-1} - q_{i+1}) + k_p q_i = friction_i,

    and the floor is a belt moving at -V: a stuck block (x_i' = 0) has q_i' = -V.
    """
    n = check_count("n_blocks", n_blocks, lo=1, hi=1000)
    kc = _real("coupling", coupling, 0.0)
    kp = _real("leaf", leaf, 0.0, lo_open=True)
    m = _real("mass", mass, 0.0, lo_open=True)
    V = _real("driver_speed", driver_speed)
    c = _real("damping", damping, 0.0)
    lap = 2 * np.eye(n) - np.eye(n, k=1) - np.eye(n, k=-1)
    lap[0, 0] = lap[-1, -1] = 1.0 if n > 1 else 0.0
    law = Coulomb(static=static, kinetic=kinetic)
    return System(mass=np.full(n, m), stiffness=kp * np.eye(n) + kc * lap,
                  damping=np.full(n, c),
                  contacts=[Contact(dof=i, belt=-V, friction=law) for i in range(n)])
