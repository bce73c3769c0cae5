"""Time integrators (OdeSolver-shaped) and static load stepping.

They drive a :class:`solver.system.MechanicalSystem`.

>>> import numpy as np
>>> from solver.system import LinearSystem
>>> from solver.integrators import HHT
>>> hht = HHT(LinearSystem(np.eye(1), [[1.0]]), 0.0, [1.0], [0.0], t_bound=1.0, h=0.01)
>>> q, v = hht.advance_to(1.0)
>>> bool(abs(q[0] - np.cos(1.0)) < 1e-4)
True
"""

from solver.integrators.base import FixedStepIntegrator, Integrator
from solver.integrators.explicit import AdamsBashforthMoulton
from solver.integrators.first_order import FirstOrderForm
from solver.integrators.generalized_alpha import HHT, GeneralizedAlpha, GeneralizedAlphaBase
from solver.integrators.scipy_ivp import BDF, DOP853, LSODA, RK45, AdamsVODE, IvpAdapter, Radau
from solver.integrators.static import StaticLoadStepping

__all__ = [
    "AdamsBashforthMoulton",
    "AdamsVODE",
    "BDF",
    "DOP853",
    "FirstOrderForm",
    "FixedStepIntegrator",
    "GeneralizedAlpha",
    "GeneralizedAlphaBase",
    "HHT",
    "Integrator",
    "IvpAdapter",
    "LSODA",
    "RK45",
    "Radau",
    "StaticLoadStepping",
]
