"""The closed loop of one region: plant (eq. 1) + contact (eq. 2) + a controller's law.

This is the one home of the closed-loop equations. The continuous simulator, the
stability analysis and the batched kernels all build their matrices here, from a
controller's own :class:`~semidamp.control.base.Law` (its ``guards()``/``law(signs)``
description), never from scenario gains.

Notation: plant state s = [x, ẋ], measurement y = C_y s = [x, ẋ, F] with
F = k x + b ẋ in the region, controller state ξ (:class:`~semidamp.control.base.StateBlock`),
command F_c = p(t) + D y − b_v ẋ + C ξ.

- continuous control: ż = Z z on z = [x, ẋ, ξ, 1, τ, τ², …] (the polynomial input
  p(t₀ + τ) carried as states), :func:`continuous_matrix`;
- sampled force control with a zero-order hold: s_{k+1} = Φ s_k + Γ F_c,k,
  :func:`sampled_matrix`;
- speed mode (section 5.2): the robot's velocity follows the held reference v_r through
  a lag τ, :func:`speed_matrix` with a :class:`~semidamp.control.speed.SpeedMode`.
"""

from __future__ import annotations

import math

import numpy as np

from .control.base import Law

__all__ = ["measurement_matrix", "shift_polynomial", "continuous_matrix", "region_accel",
           "sampled_matrix", "velocity_plant", "delay_line", "speed_matrix", "discrete_closed_loop"]


def measurement_matrix(ke: float, be: float) -> np.ndarray:
    """C_y (3 × 2) with y = [x, ẋ, F] = C_y [x, ẋ] and F = ke x + be ẋ (eq. 2).

    Parameters
    ----------
    ke, be : float
        Contact stiffness [N/m] and damping [N·s/m] of the region (0 out of contact).
    """
    return np.array([[1.0, 0.0], [0.0, 1.0], [ke, be]])


def shift_polynomial(coefficients, t0: float) -> np.ndarray:
    """Ascending coefficients q of p(t₀ + τ) in τ, given those of p(t):
    q_j = Σ_{i>=j} C(i, j) c_i t₀^(i−j)."""
    c = [float(v) for v in coefficients]
    n = len(c)
    return np.array([sum(math.comb(i, j) * c[i] * t0 ** (i - j) for i in range(j, n)) for j in range(n)])


def _law_rows(law: Law, bv=None) -> np.ndarray:
    """D (1 × 3) over y = [x, ẋ, F], with b_v frozen at b_v0; or, given frozen values
    ``bv`` [N·s/m] (n,), their stack (n, 1, 3), each row as ``law`` with b_v0 = bv[i]."""
    if bv is None:
        return np.array([[law.kx, law.kv - law.bv0, law.kF]])
    bv = np.asarray(bv, dtype=float).reshape(-1)
    D = np.empty((bv.size, 1, 3))
    D[:, 0, 0], D[:, 0, 1], D[:, 0, 2] = law.kx, law.kv - bv, law.kF
    return D


def continuous_matrix(plant, law: Law, ke: float, be: float, t0: float) -> np.ndarray:
    """Augmented Z of the continuous closed loop in one region (b_v frozen at b_v0).

    The plant's (A, B) (eq. 1 with F_e = k x + b ẋ) closed by the law with F measured
    ideally: F_c = p(t) + K_x x + K_v ẋ + C ξ (eqs. 3, 9; :meth:`Law.feedback`), on
    z = [x, ẋ, ξ, 1, τ, …] with τ = t − t₀.

    Parameters
    ----------
    plant : Plant
        Eq. (1).
    law : Law
        The controller's law in the region (its ``state``, if any, continuous-time).
    ke, be : float
        Contact stiffness [N/m] and damping [N·s/m] of the region.
    t0 : float
        Start of the piece [s]; p(t) is re-expanded around it.

    Returns
    -------
    ndarray, shape (2 + n_ξ + len(offset), same)
        ż = Z z; the first 2 + n_ξ rows are the dynamics, the rest the polynomial input.
    """
    A, B = plant.state_matrices(ke, be)
    q = shift_polynomial(law.offset, t0)
    st = law.state
    n_xi = 0 if st is None else st.size
    if st is not None and st.period != 0.0:
        raise ValueError(f"the law's internal state is updated every {st.period:g} s: "
                         "it needs a sampled loop (controller.period > 0)")
    n = 2 + n_xi + len(q)
    p0 = 2 + n_xi                                   # index of the constant 1
    Z = np.zeros((n, n))
    kx, kv = law.feedback(ke, be)
    Z[:2, :2] = A + B @ np.array([[kx, kv]])
    Z[:2, p0:] = B @ q[None, :]
    if st is not None:
        Ax, Bx, Cx, ex = st.matrices()
        Z[:2, 2:p0] = B @ Cx
        Z[2:p0, :2] = Bx @ measurement_matrix(ke, be)
        Z[2:p0, 2:p0] = Ax
        Z[2:p0, p0] = ex
    for k in range(1, len(q)):
        Z[p0 + k, p0 + k - 1] = k  # d/dτ τ^k = k τ^(k−1)
    return Z


def region_accel(plant, law: Law, ke: float, be: float) -> tuple[float, float, float]:
    """(K_x, K_v, B_1) of M ẍ = p(t) + K_x x + (K_v − B_1 x) ẋ in a region whose damping
    depends on x (b_v = b_v0 + b_v1 (x − x_c)); eq. (1) with eq. (9), F measured ideally.

    Parameters
    ----------
    plant : Plant
    law : Law
        A static law (no internal state).
    ke, be : float
        Contact stiffness [N/m] and damping [N·s/m] of the region.

    Returns
    -------
    K_x [N/m], K_v [N·s/m], B_1 [N·s/m²] : float
    """
    if law.state is not None:
        raise ValueError("a law with internal state must be affine (b_v1 = 0)")
    A, _ = plant.state_matrices(ke, be)
    M = plant.mass
    fx, fv = law.feedback(ke, be)              # F_c's static gains, b_v frozen at b_v0
    return M * A[1, 0] + fx, M * A[1, 1] + fv + law.bv1 * law.xc, law.bv1


def discrete_closed_loop(Phi: np.ndarray, Gamma: np.ndarray, Cy: np.ndarray, D: np.ndarray,
                         state=None) -> np.ndarray:
    """[[Φ + Γ D C_y, Γ C], [B C_y, A]]: plant s_{k+1} = Φ s_k + Γ u_k, y_k = C_y s_k,
    controller u_k = D y_k + C ξ_k, ξ_{k+1} = A ξ_k + B y_k.

    Parameters
    ----------
    Phi, Gamma : ndarray
        The plant's one-period transition (n_s × n_s) and input (n_s × 1) matrices.
    Cy : ndarray
        Measurement matrix (3 × n_s).
    D : ndarray
        The controller's feedthrough (1 × 3).
    state : (A, B, C) or None
        The controller's discrete state, if any.

    Any argument may be a stack (leading axes, NumPy broadcasting): each matrix of the
    result is then computed by the same products as alone (``np.matmul`` runs its one
    kernel per matrix of a stack).

    Returns
    -------
    ndarray
        The closed-loop matrix on [s, ξ] (a stack of them, for stacked arguments).
    """
    top = Phi + Gamma @ D @ Cy
    if state is None:
        return top
    Ax, Bx, Cx = state
    n_s, n_x = Phi.shape[-1], np.shape(Ax)[-1]
    low = Bx @ Cy
    stack = np.broadcast_shapes(top.shape[:-2], low.shape[:-2], np.shape(Cx)[:-2], np.shape(Ax)[:-2])
    out = np.zeros(stack + (n_s + n_x, n_s + n_x))
    out[..., :n_s, :n_s] = top
    out[..., :n_s, n_s:] = Gamma @ Cx
    out[..., n_s:, :n_s] = low
    out[..., n_s:, n_s:] = Ax
    return out


def _discrete_state(law: Law, T: float):
    st = law.state
    if st is None:
        return None
    if st.period != T:
        raise ValueError(f"the law's internal state is updated every {st.period:g} s, "
                         f"not at the control period {T:g} s")
    Ax, Bx, Cx, _ = st.matrices()
    return Ax, Bx, Cx


def sampled_matrix(plant, law: Law, ke: float, be: float, T: float, bv=None) -> np.ndarray:
    """Closed-loop matrix of the sampled force loop over one period (zero-order hold of
    F_c; b_v frozen at b_v0) on [x, ẋ, ξ].

    Parameters
    ----------
    plant : Plant
    law : Law
        The law in the region (a ``state``, if any, updated every T).
    ke, be : float
        Contact stiffness [N/m] and damping [N·s/m] of the region.
    T : float
        Control period [s].
    bv : array_like, optional
        Frozen virtual damping values [N·s/m]: the stack (n, ·, ·) of the matrices with
        b_v0 = bv[i], each equal to the matrix of ``law`` with that b_v0.
    """
    from scipy.linalg import expm  # imported where used: import semidamp stays light
    E = expm(plant.held_input_matrix(ke, be) * T)
    return discrete_closed_loop(E[:2, :2], E[:2, 2:], measurement_matrix(ke, be), _law_rows(law, bv),
                                _discrete_state(law, T))


def velocity_plant(lag: float, T: float) -> tuple[np.ndarray, np.ndarray]:
    """(Φ, Γ) of a velocity-controlled robot over one period: τ v̇ = v_r − v, ẋ = v, with
    v_r held (exact); for τ = 0 the velocity jumps to v_r at the sample.

    Parameters
    ----------
    lag : float
        τ [s], >= 0.
    T : float
        Period [s].
    """
    a = math.exp(-T / lag) if lag > 0 else 0.0
    phi = lag * (1.0 - a)
    return np.array([[1.0, phi], [0.0, a]]), np.array([[T - phi], [1.0 - a]])


def delay_line(A, B, C, D, d: int):
    """A discrete system (A, B, C, D) followed by a delay of d samples: its output enters
    a shift register q₁…q_d and the delayed output is q_d.

    Parameters
    ----------
    A, B, C, D : ndarray
        The system (C and D have one row); B and D may be stacks (n, ·, ·) of inputs
        for one A and C.
    d : int
        Delay [samples], >= 0.

    Returns
    -------
    A, B, C, D : ndarray
        The series, on [ξ, q₁…q_d].
    """
    if d == 0:
        return A, B, C, D
    n, m = A.shape[0], B.shape[-1]
    A2 = np.zeros((n + d, n + d))
    B2 = np.zeros(np.broadcast_shapes(B.shape[:-2], D.shape[:-2]) + (n + d, m))
    A2[:n, :n], B2[..., :n, :] = A, B
    A2[n, :n], B2[..., n, :] = C[0], D[..., 0, :]   # q₁ ← output
    for i in range(1, d):
        A2[n + i, n + i - 1] = 1.0            # q_{i+1} ← q_i
    C2 = np.zeros((1, n + d))
    C2[0, n + d - 1] = 1.0                    # the oldest
    return A2, B2, C2, np.zeros(D.shape[:-2] + (1, m))


def speed_matrix(speed, law: Law, ke: float, be: float, lag: float, delay: int = 0, bv=None) -> np.ndarray:
    """Closed-loop matrix of the speed-mode loop (section 5.2) over one period, on
    [x, ẋ, speed-mode state, ξ, q₁…q_d] (saturation and acceleration limits left out).

    Parameters
    ----------
    speed : SpeedMode
        The PC-side speed mode (its period T and mass M).
    law : Law
        The force law it wraps, in the region.
    ke, be : float
        Contact stiffness [N/m] and damping [N·s/m] of the region.
    lag : float
        The robot's velocity lag τ [s].
    delay : int
        The robot's command delay [periods].
    bv : array_like, optional
        Frozen virtual damping values [N·s/m]: the stack (n, ·, ·) of the matrices with
        b_v0 = bv[i], each equal to the matrix of ``law`` with that b_v0.
    """
    T = speed.period
    Phi, Gamma = velocity_plant(lag, T)
    A, B, C, D = delay_line(*speed.linear(_law_rows(law, bv), _discrete_state(law, T)), delay)
    return discrete_closed_loop(Phi, Gamma, measurement_matrix(ke, be), D, (A, B, C))
