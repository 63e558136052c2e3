"""Exact linearisation of eqs (1)-(14) about an equilibrium: M, C, K in (alpha, theta, phi).

The derivatives are taken by complex step, f'(x) = Im f(x + ih) / h with h = 1e-30, on
the same functions the simulator integrates: exact to rounding (no truncation error) and
never out of step with the nonlinear model. The matrices are kept split by physical
source so that they can be set against the paper's closed-form blocks of eq (17); the
terms the paper drops (the stationary tyre forces' stiffness, the gyroscopic coupling)
are kept here and listed in ``docs/model.md``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from chatter_monitor.model.equations import (
    contact_forces,
    generalised_forces,
    mass_diagonal,
    tyre_levers,
)
from chatter_monitor.model.linearisation import LinearModel

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from chatter_monitor.model.equilibrium import Equilibrium
    from chatter_monitor.model.parameters import MotorcycleParameters

__all__ = ["linearise"]

_H = 1e-30


def _perturbed_states(x0: NDArray) -> NDArray:
    """Six copies of the state, copy j with i*h added to component j: shape (6, 6)."""
    return x0[:, None] + 1j * _H * np.eye(6)


def linearise(eq: Equilibrium, p: MotorcycleParameters) -> LinearModel:
    """Linearise eqs (1)-(3) about ``eq``, keeping every term."""
    u = eq.inputs
    x = _perturbed_states(np.array([eq.alpha0, 0.0, eq.phi0, 0.0, 0.0, 0.0]))
    q, qd = (x[0], x[1], x[2]), (x[3], x[4], x[5])

    # d Q_source / d x for each source: columns are the 6 state directions
    sources = generalised_forces(q, qd, u, p)
    jac = {name: np.imag(np.asarray(val)) / _H for name, val in sources._asdict().items()}

    # tyre terms split into the force variation (B0 dF) and the stationary part (dB F0)
    f_pert = np.array(contact_forces(q, qd, u, p))  # (3 forces, 6 directions)
    d_f = np.imag(f_pert) / _H
    f0 = np.real(f_pert[:, 0])
    b_pert = tyre_levers(x[0], x[2], u, p)  # (3 rows, 3 forces, 6 directions)
    b0 = np.real(b_pert[..., 0])
    d_b = np.imag(b_pert) / _H
    normal_var = b0[:, 2:3] @ d_f[2:3]
    normal_stat = d_b[:, 2, :] * f0[2]
    tang_var = b0[:, :2] @ d_f[:2]
    tang_stat = d_b[:, 0, :] * f0[0] + d_b[:, 1, :] * f0[1]

    def k_of(j: NDArray) -> NDArray:
        return -j[:, :3]

    def c_of(j: NDArray) -> NDArray:
        return -j[:, 3:]

    stiffness = {
        "suspension": k_of(jac["suspension"]),
        "gravity": k_of(jac["gravity"]),
        "normal": k_of(normal_var),
        "normal_stationary": k_of(normal_stat),
        "chain": k_of(jac["chain"]),
        "tangential": k_of(tang_var),
        "tangential_stationary": k_of(tang_stat),
    }
    damping = {
        "suspension": c_of(jac["suspension"]),
        "tangential": c_of(tang_var),
        "gyro": c_of(jac["gyro"]),
    }
    m = np.diag(np.real(mass_diagonal(eq.alpha0, p)).astype(float))
    return LinearModel(
        M=m,
        C=sum(damping.values(), start=np.zeros((3, 3))),
        K=sum(stiffness.values(), start=np.zeros((3, 3))),
        stiffness=stiffness,
        damping=damping,
        force_rows={"fx": d_f[0], "fy": d_f[1], "fz": d_f[2]},
    )
