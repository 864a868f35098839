"""Exact closed-form propagation of the held-input plant in one contact region.

In one region of eq. (1), with the command u held over the step (zero-order hold),

    M ẍ + c ẋ + k x = u,    M > 0, c >= 0, k >= 0,

c = b + b_e (plant friction plus environment damping) and k = k_e (0 out of
contact). With z = [x, ẋ, u] this is ż = A z, A = [[0, 1, 0], [-k/M, -c/M, 1/M],
[0, 0, 0]], and z(t) = expm(A t) z(0). :class:`HeldInput2` evaluates the first two
rows of expm(A t) in closed form, in plain Python floats.

Notation: a = c/M, w = k/M, s = -a/2, q = s² - w; for a step t the dimensionless
α = a t/2, β = q t², W = w t², r = sqrt(|β|) and z± = λ± t, λ± = s ± sqrt(q) the
roots of λ² + a λ + w; ρ = max |λ±| the spectral radius. With
C = cosh r, S̃ = sinh(r)/r for q > 0 (cos r, sin(r)/r for q < 0; both 1 at q = 0),
the 2×2 block is e^{st}[C I + t S̃ (A - s I)], i.e.

    Φ11 = e^{-α}(C + α S̃),  Φ12 = t S1,  Φ21 = -w t S1,  Φ22 = e^{-α}(C - α S̃),
    S1 = e^{-α} S̃,

and the input response is (x←u, v←u) = (t² g, t S1)/M with
g = ∫₀¹ τ e^{-ατ} S̃(βτ²) dτ, the second divided difference of exp at 0, z+, z-.
Each piece is formed only where it does not cancel:

- q > 0 and r >= 1 (well separated real roots): the modal form with e± = e^{z±},
  S1 = (e+ - e-)/(2r), Φ11 = (|z-| e+ - |z+| e-)/(2r), Φ22 = (|z-| e- - |z+| e+)/(2r)
  (no cosh·e^{-α} = inf·0), with λ+ = w/λ- (s + sqrt(q) cancels for a slow mode);
- otherwise (complex, equal or close roots) the C, S̃ form above, smooth through q = 0;
- g = (1 - Φ11)/W (the particular solution u/k) only where Φ11 <= 1/2. Elsewhere:
  for ρt <= 2.5 the series e^α g = Σ_j β^j φ_{2j+2}(α), φ_k(α) = Σ_i α^i/(i+k)!
  (positive terms for β >= 0); for r >= 1 the divided difference
  (φ1(z+) - φ1(z-))/(2r), φ1(z) = (e^z - 1)/z; for close real roots (then |z+| > 0.5)
  (S1 - φ1(z-))/z+; for complex roots the sum of non-negative terms
  g = [1 - e^{-α}(1 + α) + α e^{-α}(1 - S̃) + 2 e^{-α} sin²(r/2)]/W.

No exponent is positive (s <= 0 and sqrt(q) <= |s|), so nothing overflows.
"""

from __future__ import annotations

import math

__all__ = ["HeldInput2"]

_F = tuple(1.0 / math.factorial(n) for n in range(40))
_SERIES_MAX = 2.5        # ρt up to which the series for g is used where 1 - Φ11 cancels


def _series_pairs(m: float) -> tuple[tuple[float, float], ...]:
    """The (1/(2j+3)!, 1/(2j+2)!) for j = J..0 of the series for g with max(α, r) <= m:
    the terms of total degree n > 2J left out are below (n/2+1) m^n/(n+2)! summed,
    < 1e-19 (and e^α g >= 0.028 for ρt <= 2.5)."""
    n = 2
    while sum((i / 2 + 1) * m ** i / math.factorial(i + 2) for i in range(n + 1, n + 40)) > 1e-19:
        n += 2
    return tuple((_F[2 * j + 3], _F[2 * j + 2]) for j in range(n // 2, -1, -1))


_SERIES = tuple(_series_pairs((i + 1) / 64) for i in range(161))    # for m < (i+1)/64


def _phi1(z: float) -> float:
    """φ1(z) = (e^z - 1)/z, accurate for all z <= 0."""
    return math.expm1(z) / z if z != 0.0 else 1.0


class HeldInput2:
    """Exact propagator of M ẍ + c ẋ + k x = u with u held constant over the step.

    Parameters
    ----------
    mass : float
        M [kg], > 0.
    damping : float
        c [N·s/m], >= 0: plant friction plus environment damping b_e.
    stiffness : float
        k [N/m], >= 0: environment stiffness k_e (0 out of contact).

    Attributes
    ----------
    rho : float
        ρ [1/s], the spectral radius of the 2×2 block (the fastest rate of the region).

    Notes
    -----
    The results are expm(A dt) @ [x, v, u] for A = [[0, 1, 0], [-k/M, -c/M, 1/M],
    [0, 0, 0]] to a few roundings of the problem's own conditioning (its first-order
    change under a relative change of one rounding in each datum), in every regime:
    under-, over-, near-critically and critically damped, free motion, tiny or huge
    k, heavy damping (measured: 2.5 eps at most; ``tests/test_propagate.py`` says how).
    ``scipy.linalg.expm`` on the same matrix is within 2e-14 for ρ dt <= 3 but loses
    the small entries of this badly scaled matrix beyond. The methods take and
    return plain Python floats.
    """

    __slots__ = ("mass", "damping", "stiffness", "_a", "_w", "_im", "_h", "_q", "_sq",
                 "_lp", "_lm", "rho")

    def __init__(self, mass: float, damping: float, stiffness: float):
        M, c, k = float(mass), float(damping), float(stiffness)
        if not (M > 0.0 and c >= 0.0 and k >= 0.0) or not all(map(math.isfinite, (M, c, k))):
            raise ValueError(f"need finite M > 0, c >= 0, k >= 0; got {M}, {c}, {k}")
        self.mass, self.damping, self.stiffness = M, c, k
        self._a, self._w, self._im = c / M, k / M, 1.0 / M     # the entries of A
        h = self._h = 0.5 * self._a                              # -s
        q = self._q = h * h - self._w
        sq = self._sq = math.sqrt(abs(q))
        if q >= 0.0:
            lm = -(h + sq)
            self._lm, self._lp = lm, (self._w / lm if lm != 0.0 else 0.0)
            self.rho = -lm
        else:
            self._lm = self._lp = 0.0
            self.rho = math.sqrt(self._w)

    def accel(self, x: float, v: float, u: float) -> float:
        """Acceleration from eq. (1), ẍ = (u - c ẋ - k x)/M.

        Parameters
        ----------
        x : float
            Position [m].
        v : float
            Velocity ẋ [m/s].
        u : float
            Force command [N].

        Returns
        -------
        float
            ẍ [m/s²].
        """
        return (u - self.damping * v - self.stiffness * x) / self.mass

    def coefficients(self, dt: float) -> tuple[float, float, float, float, float, float]:
        """The first two rows of expm(A dt): the exact step for a fixed ``dt``.

        Parameters
        ----------
        dt : float
            Step [s], >= 0.

        Returns
        -------
        tuple of 6 float
            (x←x [1], x←v [s], x←u [m/N], v←x [1/s], v←v [1], v←u [m/(N·s)]), so that
            x(dt) = c0 x + c1 v + c2 u and ẋ(dt) = c3 x + c4 v + c5 u.
        """
        t = dt
        if t == 0.0:
            return 1.0, 0.0, 0.0, 0.0, 1.0, 0.0
        q, al, r = self._q, self._h * t, self._sq * t
        W = self._w * t * t
        if q > 0.0 and r >= 1.0:                      # well separated real roots
            zp, zm = self._lp * t, self._lm * t
            ep, em, d = math.exp(zp), math.exp(zm), 2.0 * r
            s1 = (ep - em) / d
            p11 = (zp * em - zm * ep) / d
            p22 = (zp * ep - zm * em) / d
            g = (1.0 - p11) / W if p11 <= 0.5 else (_phi1(zp) - _phi1(zm)) / d
        else:
            e = math.exp(-al)
            if r == 0.0:                              # critical damping (or r underflows)
                cr = sr = 1.0
            elif q > 0.0:
                cr, sr = math.cosh(r), math.sinh(r) / r
            else:
                cr, sr = math.cos(r), math.sin(r) / r
            s1 = e * sr
            p11 = e * (cr + al * sr)
            p22 = e * (cr - al * sr)
            if p11 <= 0.5:
                g = (1.0 - p11) / W
            elif self.rho * t <= _SERIES_MAX:
                # e^α g = Σ_j β^j φ_(2j+2)(α), φ_k(α) = Σ_i α^i/(i+k)! (positive terms for
                # β >= 0): the recurrence φ_k = 1/k! + α φ_(k+1) downwards, Horner in β
                be, phi, g = q * t * t, 0.0, 0.0
                for fo, fe in _SERIES[int((al if al > r else r) * 64.0)]:
                    phi = fe + al * (fo + al * phi)
                    g = phi + be * g
                g *= e
            elif q >= 0.0:                            # close real roots, |z+| > 0.5
                zp, zm = self._lp * t, self._lm * t
                g = (s1 - _phi1(zm)) / zp
            else:                                     # complex roots, α < 1.7, r > 1.8
                hs = math.sin(0.5 * r)
                g = (-math.expm1(-al) - al * e + al * e * (1.0 - sr) + 2.0 * e * hs * hs) / W
        s = s1 * t
        im = self._im
        return p11, s, g * t * t * im, -self._w * s, p22, s * im

    def propagate(self, x: float, v: float, u: float, dt: float) -> tuple[float, float]:
        """The state after ``dt`` with the force ``u`` held.

        Parameters
        ----------
        x : float
            Position at the start [m].
        v : float
            Velocity ẋ at the start [m/s].
        u : float
            Force command, held over the step [N].
        dt : float
            Step [s], >= 0.

        Returns
        -------
        tuple of 2 float
            (x [m], ẋ [m/s]) after ``dt``.
        """
        c0, c1, c2, c3, c4, c5 = self.coefficients(dt)
        return c0 * x + c1 * v + c2 * u, c3 * x + c4 * v + c5 * u

    def evaluate(self, x0: float, v0: float, u: float, dt: float) -> tuple[float, float, float]:
        """The dense solution for event location: position, velocity and acceleration
        ``dt`` after (``x0``, ``v0``), with the force ``u`` held.

        Parameters
        ----------
        x0, v0 : float
            Position [m] and velocity ẋ [m/s] at the start.
        u : float
            Force command held since the start [N].
        dt : float
            Time since the start [s], >= 0.

        Returns
        -------
        tuple of 3 float
            (x [m], ẋ [m/s], ẍ [m/s²]) after ``dt``.
        """
        c0, c1, c2, c3, c4, c5 = self.coefficients(dt)
        x, v = c0 * x0 + c1 * v0 + c2 * u, c3 * x0 + c4 * v0 + c5 * u
        return x, v, (u - self.damping * v - self.stiffness * x) / self.mass
