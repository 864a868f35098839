"""Limited-memory BFGS on a sliding window of contact samples (the well-posed form).

The cost is the window's least-squares cost J(z) = Σ_{last N} (F_i − k̃x_i − b̃ẋ_i)²,
kept as running sums so that J and ∇J cost O(1). Because J is quadratic, the curvature
pair of every stored step s is exact for the current window: y = ∇²J s = 2 A s (so
stored steps never go stale). The two-loop recursion (Nocedal & Wright, Algorithm 7.4,
p. 178) starts from the Jacobi scaling H₀ = diag(1/(2a₁₁), 1/(2a₂₂)), which removes the
units mismatch between k̃ [N/m] and b̃ [N·s/m]. Steps satisfy the Wolfe conditions
(30)–(31); at most ``n_max`` iterations run per sample.

Bounds k̃ ≥ k_min, b̃ ≥ 0 as in :func:`~semidamp.estimation.bfgs.bfgs_minimize`: a
variable on its bound whose gradient points out is fixed and the free one takes the
exact one-dimensional Newton step of its Jacobi scaling (J is quadratic), an accepted
step that would leave the box is cut at the boundary, and the stopping test uses the
projected gradient. Stored pairs stay exact (y = 2 A s of the step actually taken).
"""

from __future__ import annotations

import math
from collections import deque

from .base import K_MIN, Estimate, EstimatorBase, check_k_min, valid_sample
from .linesearch import active_set, box_step, pushed_out, wolfe_step

__all__ = ["LBFGSEstimator"]


class LBFGSEstimator(EstimatorBase):
    """Sliding-window L-BFGS.

    Parameters
    ----------
    k0, b0 : float
        Initial estimate [N/m, N·s/m].
    memory : int
        Number m of stored steps.
    window : int
        Number N of most recent contact samples in the cost.
    delta1, delta2 : float
        Wolfe constants.
    eps : float
        Stop when ‖∇J‖/N <= eps (the per-sample gradient of Algorithm 1's test).
    n_max : int
        Iteration cap per sample.
    k_min : float
        Lower bound of k̃ [N/m], > 0; b̃ ≥ 0 always.
    """

    def __init__(self, k0: float = 1000.0, b0: float = 0.0, *, memory: int = 5, window: int = 20,
                 delta1: float = 0.1, delta2: float = 0.5, eps: float = 1e-3, n_max: int = 10,
                 k_min: float = K_MIN) -> None:
        if memory < 1 or window < 2:
            raise ValueError(f"estimator.memory={memory!r}, estimator.window={window!r}: need memory >= 1, window >= 2")
        if not 0.0 < delta1 < delta2 < 1.0:
            raise ValueError(f"estimator.delta1={delta1!r}, estimator.delta2={delta2!r}: need 0 < delta1 < delta2 < 1")
        self.k0, self.b0 = float(k0), float(b0)
        self.memory, self.window = int(memory), int(window)
        self.delta1, self.delta2, self.eps, self.n_max = delta1, delta2, eps, int(n_max)
        self.k_min = check_k_min(k_min)
        self.reset()

    def reset(self) -> None:
        """Empty window and memory; back to the initial estimate (clipped into the feasible set)."""
        self.z = self._feasible_prior(self.k0, self.b0)
        self.samples: deque = deque()
        self.sums = [0.0] * 5        # Σx², Σxẋ, Σẋ², ΣFx, ΣFẋ
        self.steps: deque = deque(maxlen=self.memory)
        self._since_refresh = 0
        self._est = Estimate(*self.z, False, 0)
        self.iterations = 0

    def _add(self, row, sign):
        for i, v in enumerate(row):
            self.sums[i] += sign * v

    def update(self, x: float, xdot: float, force: float) -> Estimate:
        """Slide the window by one sample and iterate L-BFGS from the previous z."""
        if not valid_sample(x, xdot, force):
            return self._est
        row = (x * x, x * xdot, xdot * xdot, force * x, force * xdot)
        self.samples.append(row)
        self._add(row, 1.0)
        if len(self.samples) > self.window:
            self._add(self.samples.popleft(), -1.0)
        self._since_refresh += 1
        if self._since_refresh >= self.window:     # bound the drift of running sums
            self.sums = [sum(r[i] for r in self.samples) for i in range(5)]
            self._since_refresh = 0
        a11, a12, a22, c1, c2 = self.sums
        n = len(self.samples)

        def grad(k, b):
            return 2.0 * (a11 * k + a12 * b - c1), 2.0 * (a12 * k + a22 * b - c2)

        def cost(k, b):
            return k * (a11 * k + a12 * b) + b * (a12 * k + a22 * b) - 2.0 * (c1 * k + c2 * b)

        h01 = 1.0 / (2.0 * a11) if a11 > 0 else 1.0
        h02 = 1.0 / (2.0 * a22) if a22 > 0 else 1.0
        k, b = self.z
        lo1, lo2 = self.k_min, 0.0
        used1 = used2 = False
        g1, g2 = grad(k, b)
        f = cost(k, b)
        converged, it = False, 0
        while True:
            fix1, fix2 = active_set(k, b, g1, g2, lo1, lo2)
            used1, used2 = used1 or fix1, used2 or fix2
            if math.hypot(0.0 if fix1 else g1, 0.0 if fix2 else g2) / n <= self.eps:   # projected gradient
                converged = True
                break
            if it >= self.n_max:
                break
            if not (fix1 or fix2):
                d1, d2, dphi0 = self._direction(g1, g2, a11, a12, a22, h01, h02)
                grown = pushed_out(k, b, d1, d2, lo1, lo2, fix1, fix2)
                if grown is not None:
                    fix1, fix2 = grown
            if fix1 or fix2:                           # the free variable: its 1-D Newton step
                d1 = 0.0 if fix1 else -h01 * g1
                d2 = 0.0 if fix2 else -h02 * g2
                dphi0 = g1 * d1 + g2 * d2
                used1, used2 = used1 or fix1, used2 or fix2
            if not dphi0 < 0.0:                        # no feasible descent direction left
                break

            def phi(gam, k=k, b=b, d1=d1, d2=d2):
                kk, bb = k + gam * d1, b + gam * d2
                p1, p2 = grad(kk, bb)
                return cost(kk, bb), d1 * p1 + d2 * p2
            gam = wolfe_step(phi, f, dphi0, delta1=self.delta1, delta2=self.delta2)
            if gam is None:
                break
            k, b, s1, s2, hit1, hit2 = box_step(k, b, d1, d2, gam, lo1, lo2)
            used1, used2 = used1 or hit1, used2 or hit2
            self.steps.append((s1, s2))
            g1, g2 = grad(k, b)
            f = cost(k, b)
            it += 1
        self.iterations = it
        if not (math.isfinite(k) and math.isfinite(b)):
            return self._est                                       # discarded: nothing changes
        self.z = (k, b)
        return self._publish(k, b, converged, (used1 and k <= lo1, used2 and b <= lo2))

    def _direction(self, g1, g2, a11, a12, a22, h01, h02):
        """d = −H∇J by the two-loop recursion with exact pairs y = 2 A s for the current
        window (falls back to −H₀∇J when that is not a descent direction)."""
        q1, q2 = g1, g2
        pairs = []
        for s1, s2 in reversed(self.steps):
            y1, y2 = 2.0 * (a11 * s1 + a12 * s2), 2.0 * (a12 * s1 + a22 * s2)
            ys = y1 * s1 + y2 * s2
            if ys <= 1e-300:
                continue
            rho = 1.0 / ys
            alpha = rho * (s1 * q1 + s2 * q2)
            q1, q2 = q1 - alpha * y1, q2 - alpha * y2
            pairs.append((s1, s2, y1, y2, rho, alpha))
        r1, r2 = h01 * q1, h02 * q2
        for s1, s2, y1, y2, rho, alpha in reversed(pairs):
            beta = rho * (y1 * r1 + y2 * r2)
            r1, r2 = r1 + s1 * (alpha - beta), r2 + s2 * (alpha - beta)
        d1, d2 = -r1, -r2
        dphi0 = g1 * d1 + g2 * d2
        if not dphi0 < 0.0:
            d1, d2 = -h01 * g1, -h02 * g2
            dphi0 = g1 * d1 + g2 * d2
        return d1, d2, dphi0
