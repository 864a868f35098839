"""The paper's learner: BFGS with a Wolfe line search (section 4.1, Algorithm 1).

Canonical reading (``bfgs``): on every contact sample, run Algorithm 1 on that sample's
cost J(z) = (F − k̃x − b̃ẋ)² (eqs. 17–18) with gradient eq. (20); z and the inverse
Hessian approximation B⁻¹ (eq. 29, B₀⁻¹ = I) carry over from sample to sample.

Corrections to the printed equations, implemented here:

- eq. (21): the Hessian of J is +2 [x², xẋ; xẋ, ẋ²] (the paper prints minus signs);
- eq. (23): the Newton step is z_{k+1} = z_k − H⁻¹∇J (the paper prints +);
- eq. (30): f(z_k) is J(z_k).

The single-sample cost has a rank-1 Hessian, so each sample only informs one direction
of z: that is why the well-posed forms (``lbfgs`` on a window, ``rls``, ``ls``) exist.
Named variants: ``bfgs-fresh`` (B⁻¹ = I at every sample) and ``bfgs-cumulative`` (the
cost sums all samples so far).
"""

from __future__ import annotations

import math

from .base import K_MIN, Estimate, EstimatorBase, check_k_min, valid_sample
from .linesearch import active_set, box_step, pushed_out, wolfe_step

__all__ = ["BFGSEstimator", "bfgs_minimize"]


def bfgs_minimize(z, H, A, c, *, delta1: float, delta2: float, eps: float, n_max: int,
                  lower: tuple[float, float] | None = None):
    """Algorithm 1 on J(z) = zᵀAz − 2cᵀz + c₀ (c₀ does not affect steps), optionally
    on the box z ≥ ``lower``.

    With bounds, Algorithm 1 becomes a projected (active-set) quasi-Newton method
    (Bertsekas, *Nonlinear Programming*, 2nd ed., §2.3; the two-variable case of
    L-BFGS-B): a variable at its bound whose gradient points out of the box is fixed,
    the direction is −B⁻¹∇J on the free variables, the stopping test uses the projected
    gradient (the KKT conditions), and an accepted Wolfe step that would leave the box
    is cut at the boundary. J is convex along d, so the cut step still satisfies the
    sufficient decrease (30). Iterates never leave the box, and an iteration that
    touches no bound is the unconstrained one, operation for operation.

    Parameters
    ----------
    z : (float, float)
        Start [N/m, N·s/m] (clipped into the box).
    H : (float, float, float)
        B⁻¹ as (h11, h12, h22).
    A : (float, float, float)
        (a11, a12, a22) of the quadratic; for one sample A = φφᵀ, φ = [x, ẋ].
    c : (float, float)
        Linear term; for one sample c = Fφ.
    delta1, delta2, eps : float
        Wolfe constants (30)–(31) and the gradient tolerance of Algorithm 1.
    n_max : int
        Iteration cap.
    lower : (float, float) or None
        Lower bounds (k_min [N/m], b_min [N·s/m]); None: unconstrained.

    Returns
    -------
    z, H, converged, iterations, active
        ``active`` = (k bound, b bound): which bound held a step during this call and
        holds at the returned z.
    """
    inf = math.inf
    lo1, lo2 = lower if lower is not None else (-inf, -inf)
    k, b = z
    k, b = max(k, lo1), max(b, lo2)
    h11, h12, h22 = H
    a11, a12, a22 = A
    c1, c2 = c
    used1 = used2 = False

    def grad(k, b):  # eq. (20): ∇J = 2(A z − c) = −2 φ (F − zφ) for one sample
        return 2.0 * (a11 * k + a12 * b - c1), 2.0 * (a12 * k + a22 * b - c2)

    def cost(k, b):  # J without its constant c₀
        return k * (a11 * k + a12 * b) + b * (a12 * k + a22 * b) - 2.0 * (c1 * k + c2 * b)

    g1, g2 = grad(k, b)
    f = cost(k, b)
    it, converged = 0, False
    while True:
        fix1, fix2 = active_set(k, b, g1, g2, lo1, lo2)
        used1, used2 = used1 or fix1, used2 or fix2
        pg = math.hypot(0.0 if fix1 else g1, 0.0 if fix2 else g2)        # the projected gradient
        if pg <= eps:                                  # Algorithm 1, line 1 (the KKT test with bounds)
            converged = True
            break
        if it >= n_max:
            break
        while True:
            if not (fix1 or fix2):
                d1, d2 = -(h11 * g1 + h12 * g2), -(h12 * g1 + h22 * g2)   # line 2: d = −B⁻¹∇J
                dphi0 = g1 * d1 + g2 * d2
                if not dphi0 < 0.0:                    # lost positive definiteness: restart
                    h11, h12, h22 = 1.0, 0.0, 1.0
                    d1, d2 = -g1, -g2
                    dphi0 = -(g1 * g1 + g2 * g2)
            else:                                      # the free variable only (B⁻¹ restricted)
                d1 = 0.0 if fix1 else -(h11 if h11 > 0.0 else 1.0) * g1
                d2 = 0.0 if fix2 else -(h22 if h22 > 0.0 else 1.0) * g2
                dphi0 = g1 * d1 + g2 * d2
            grown = pushed_out(k, b, d1, d2, lo1, lo2, fix1, fix2)
            if grown is None:
                break
            fix1, fix2 = grown
        used1, used2 = used1 or fix1, used2 or fix2
        if not dphi0 < 0.0:                            # no feasible descent direction left
            break

        def phi(gam, k=k, b=b, d1=d1, d2=d2):
            kk, bb = k + gam * d1, b + gam * d2
            q1, q2 = grad(kk, bb)
            return cost(kk, bb), d1 * q1 + d2 * q2
        gam = wolfe_step(phi, f, dphi0, delta1=delta1, delta2=delta2, gamma0=1.0)  # line 3
        if gam is None:
            break
        k, b, s1, s2, hit1, hit2 = box_step(k, b, d1, d2, gam, lo1, lo2)   # line 4, eq. (28), in the box
        used1, used2 = used1 or hit1, used2 or hit2
        n1, n2 = grad(k, b)
        y1, y2 = n1 - g1, n2 - g2
        ys = y1 * s1 + y2 * s2
        if ys > 1e-300:                                # line 5, eq. (29)
            rho = 1.0 / ys
            hy1, hy2 = h11 * y1 + h12 * y2, h12 * y1 + h22 * y2
            yhy = y1 * hy1 + y2 * hy2
            a = rho + rho * rho * yhy
            h11 += a * s1 * s1 - 2.0 * rho * hy1 * s1
            h12 += a * s1 * s2 - rho * (hy1 * s2 + s1 * hy2)
            h22 += a * s2 * s2 - 2.0 * rho * hy2 * s2
        g1, g2 = n1, n2
        f = cost(k, b)
        it += 1                                        # line 6
    return (k, b), (h11, h12, h22), converged, it, (used1 and k <= lo1, used2 and b <= lo2)


class BFGSEstimator(EstimatorBase):
    """Online impedance learning by Algorithm 1 (see the module docstring).

    Parameters
    ----------
    k0, b0 : float
        z₀ = [k̃₀, b̃₀] [N/m, N·s/m]; the paper uses [1000, 0] (section 5.1).
    delta1, delta2 : float
        Wolfe constants, 0 < δ₁ < δ₂ < 1 (paper: 0.1, 0.5).
    eps : float
        Gradient tolerance ε of Algorithm 1 (paper: 1e-3 in simulation).
    n_max : int
        Iteration cap per sample (bounds the cost of one update).
    variant : str
        ``"canonical"``, ``"fresh"`` (B⁻¹ = I per sample) or ``"cumulative"`` (the
        cost of all samples so far).
    k_min : float
        Lower bound of k̃ [N/m], > 0; b̃ ≥ 0 always (the box of :func:`bfgs_minimize`).
    """

    VARIANTS = ("canonical", "fresh", "cumulative")

    def __init__(self, k0: float = 1000.0, b0: float = 0.0, *, delta1: float = 0.1, delta2: float = 0.5,
                 eps: float = 1e-3, n_max: int = 20, variant: str = "canonical", k_min: float = K_MIN) -> None:
        if not 0.0 < delta1 < delta2 < 1.0:
            raise ValueError(f"estimator.delta1={delta1!r}, estimator.delta2={delta2!r}: need 0 < delta1 < delta2 < 1")
        if not eps > 0:
            raise ValueError(f"estimator.eps={eps!r}: must be > 0")
        if variant not in self.VARIANTS:
            raise ValueError(f"variant={variant!r}: must be one of {self.VARIANTS}")
        self.k0, self.b0 = float(k0), float(b0)
        self.delta1, self.delta2, self.eps, self.n_max = delta1, delta2, eps, int(n_max)
        self.variant = variant
        self.k_min = check_k_min(k_min)
        self.reset()

    def reset(self) -> None:
        """Back to z₀ (clipped into the feasible set) and B₀⁻¹ = I."""
        self.z = self._feasible_prior(self.k0, self.b0)
        self.H = (1.0, 0.0, 1.0)
        self.A = (0.0, 0.0, 0.0)
        self.c = (0.0, 0.0)
        self._est = Estimate(*self.z, False, 0)
        self.iterations = 0

    def update(self, x: float, xdot: float, force: float) -> Estimate:
        """Run Algorithm 1 on this sample (a degenerate sample is skipped)."""
        if not valid_sample(x, xdot, force):
            return self._est
        A = (x * x, x * xdot, xdot * xdot)
        c = (force * x, force * xdot)
        if self.variant == "cumulative":
            A = tuple(p + q for p, q in zip(self.A, A))
            c = (self.c[0] + c[0], self.c[1] + c[1])
            self.A, self.c = A, c
        H = (1.0, 0.0, 1.0) if self.variant == "fresh" else self.H
        z, H, converged, it, active = bfgs_minimize(self.z, H, A, c, delta1=self.delta1, delta2=self.delta2,
                                                    eps=self.eps, n_max=self.n_max, lower=(self.k_min, 0.0))
        self.iterations = it
        if not all(math.isfinite(v) for v in (*z, *H)):
            return self._est                                       # discarded: nothing changes
        self.z, self.H = z, H
        return self._publish(z[0], z[1], converged, active)
