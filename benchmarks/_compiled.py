"""Compiled peers: the sampled loops of the paper as plain C recursions, called through ctypes.

The C below is written from the paper's equations, not from semidamp's code:

- the hybrid law of eq. (3) with the semi-active damping of eq. (9):
  F_c = M ẍ_d + k_p1 (x_d − x) + k_d (ẋ_d − ẋ) while x < 0, and
  F_c = F_d + k_p2 (F_d − F) − (b_f + b_v) ẋ, b_v = min(λ |x − x_fd|, b_v,max), while x ≥ 0;
- the contact force of eq. (2), F = k_e x + b_e ẋ in contact (x > 0), else 0;
- ``zoh_force``: the force-mode loop with a zero-order hold, x, ẋ ← Φ·[x, ẋ, F_c] per
  period, with Φ the exact ZOH map of one plant region (computed once by the caller);
  it stops at the first period that may cross the surface (the same test as an exact
  event locator must make: a sign change, or a dip the derivative bound cannot
  exclude), because it does not locate events itself;
- ``speed_loop``: the speed mode of section 5.2 with an ideal actuator,
  v_cmd,k = v_cmd,k−1 + T (F_c,k − F_k)/M, ẋ = v_cmd over the period, so x moves on a
  straight line and contact/release are located exactly (t_e = t − x/ẋ); optionally
  with the least-squares learner (2×2 normal equations with a prior, x_fd = F_d /
  max(k̂, k_min), a sample at every period in contact).

:func:`build` compiles it with ``gcc -O2 -shared -fPIC`` into a temporary directory at
benchmark time; it returns None when no C compiler is found, and the benchmarks then
skip the compiled rows.
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["build", "law_params", "CompiledPeers"]

SOURCE = r"""
#include <math.h>

/* law parameters p[]: see law_params() in _compiled.py */
enum { MC, KP1, KD, KP2, BF, LAM, BVMAX, FD, KE, BE, XFD, MAXSPEED, XD0 };
#define NXD 6  /* x_d(t) coefficients p[XD0 .. XD0+5], ascending */

static double law(const double *p, double xfd, double t, double x, double v, double F,
                  double *mode, double *bv)
{
    if (x < 0.0) {                               /* eq. (3), free motion */
        double xd = 0.0, vd = 0.0, ad = 0.0;      /* x_d, its derivatives (Horner) */
        for (int i = NXD - 1; i >= 0; i--) xd = xd * t + p[XD0 + i];
        for (int i = NXD - 1; i >= 1; i--) vd = vd * t + i * p[XD0 + i];
        for (int i = NXD - 1; i >= 2; i--) ad = ad * t + i * (i - 1) * p[XD0 + i];
        *mode = 0.0;
        *bv = 0.0;
        return p[MC] * ad + p[KP1] * (xd - x) + p[KD] * (vd - v);
    }
    double b = fmin(p[LAM] * fabs(x - xfd), p[BVMAX]);   /* eqs. (7), (9) */
    *mode = 1.0;
    *bv = b;
    return p[FD] + p[KP2] * (p[FD] - F) - (p[BF] + b) * v;
}

/* Periods k0 .. k0+n-1 of the ZOH force-mode loop in one plant region; phi holds the
   x and v rows of the exact 3x3 ZOH map of z = [x, v, u] over T. Writes t, x, v, u,
   mode, b_v of every sample into out (6 per period) and the final state into xv.
   Returns the number of periods done: fewer than n at the first period that may
   cross the surface or leaves |x| <= limit. */
long zoh_force(long k0, long n, double T, double limit, double *xv, const double *phi,
               const double *p, int contact, double *out)
{
    const double c00 = phi[0], c01 = phi[1], c02 = phi[2], c10 = phi[3], c11 = phi[4], c12 = phi[5];
    const double ke = contact ? p[KE] : 0.0, be = contact ? p[BE] : 0.0, s = contact ? 1.0 : -1.0;
    double x = xv[0], v = xv[1], mode, bv;
    long i;
    for (i = 0; i < n; i++) {
        double t = (double)(k0 + i) * T;
        double u = law(p, p[XFD], t, x, v, ke * x + be * v, &mode, &bv);
        double *o = out + 6 * i;
        o[0] = t; o[1] = x; o[2] = v; o[3] = u; o[4] = mode; o[5] = bv;
        double x1 = c00 * x + c01 * v + c02 * u, v1 = c10 * x + c11 * v + c12 * u;
        if (s * x1 <= 0.0 || !(fabs(x1) <= limit)
            || (s * v < 0.0 && 0.0 < s * v1 && fmin(s * x, s * x1) <= 2.0 * T * fmax(-s * v, s * v1)))
            break;
        x = x1;
        v = v1;
    }
    xv[0] = x;
    xv[1] = v;
    return i;
}

/* One least-squares sample (sums S[0..4] = Sxx, Sxv, Svv, SFx, SFv; S[5] = current k,
   S[6] = current b); lp = k0, b0, p0_k, p0_b. Rejected samples keep the estimate. */
static void ls_update(double *S, const double *lp, double x, double v, double F)
{
    if (!(fabs(x) < 1e100 && fabs(v) < 1e100 && fabs(F) < 1e100 && x * x + v * v > 1e-300))
        return;
    double s0 = S[0] + x * x, s1 = S[1] + x * v, s2 = S[2] + v * v, s3 = S[3] + F * x, s4 = S[4] + F * v;
    double w1 = 1.0 / lp[2], w2 = 1.0 / lp[3];
    double a11 = s0 + w1, a12 = s1, a22 = s2 + w2, c1 = s3 + w1 * lp[0], c2 = s4 + w2 * lp[1];
    double det = a11 * a22 - a12 * a12;
    if (!(det > 0.0) || !isfinite(det))
        return;
    double k = (a22 * c1 - a12 * c2) / det, b = (a11 * c2 - a12 * c1) / det;
    if (!isfinite(k) || !isfinite(b))
        return;
    S[0] = s0; S[1] = s1; S[2] = s2; S[3] = s3; S[4] = s4; S[5] = k; S[6] = b;
}

/* Periods 0 .. n-1 of the speed-mode loop with an ideal actuator. st = x, v, v_cmd,
   contact (0/1), learner started (0/1), x_fd; learn: use the LS learner (lp, S as in
   ls_update; k_min = lp[4]). Writes t, x, v, v_ref, mode, b_v, F_c per period into
   out (7 per period) and event times into ev (at most max_ev). Returns the periods
   done (fewer than n at a divergence or too many events); *n_ev gets the events. */
long speed_loop(long n, double T, double t_end, double limit, double *st, const double *p,
                int learn, const double *lp, double *S, double *out, double *ev, long max_ev,
                long *n_ev)
{
    double x = st[0], v = st[1], vcmd = st[2], xfd = st[5], mode, bv;
    int contact = st[3] != 0.0, started = st[4] != 0.0;
    long i, ne = 0;
    for (i = 0; i < n; i++) {
        double t = (double)i * T, tn = (double)(i + 1) * T;
        if (tn > t_end) tn = t_end;
        double F = contact ? p[KE] * x + p[BE] * v : 0.0;
        if (learn && contact && started) {
            ls_update(S, lp, x, v, F);
            double k = isfinite(S[5]) ? fmax(S[5], lp[4]) : lp[4];
            xfd = p[FD] / k;                                      /* eq. (5) */
        }
        double u = law(p, xfd, t, x, v, F, &mode, &bv);
        vcmd = vcmd + T * (u - F) / p[MC];                        /* section 5.2 */
        vcmd = fmax(-p[MAXSPEED], fmin(p[MAXSPEED], vcmd));
        v = vcmd;
        double *o = out + 7 * i;
        o[0] = t; o[1] = x; o[2] = v; o[3] = v; o[4] = mode; o[5] = bv; o[6] = u;
        double x1 = x + v * (tn - t), s = contact ? 1.0 : -1.0;
        if (s * x1 <= 0.0 && v != 0.0) {                          /* straight line: exact */
            double te = t - x / v;
            if (ne >= max_ev) break;
            ev[ne++] = te;
            contact = !contact;
            if (contact) started = 1;
            x1 = 0.0 + v * (tn - te);
        }
        x = x1;
        if (!(fabs(x) <= limit)) { i++; break; }
    }
    st[0] = x; st[1] = v; st[2] = vcmd; st[3] = contact; st[4] = started; st[5] = xfd;
    *n_ev = ne;
    return i;
}
"""

_NXD = 6              # x_d coefficients the C law reads (degree <= 5)
P_FD, P_KE = 7, 8     # indices of F_d and k_e in law_params() (the C enum)
_DBL = ctypes.POINTER(ctypes.c_double)


def law_params(scn, *, x_fd: float | None = None) -> np.ndarray:
    """The law parameter vector ``p`` of a scenario, in the order of the C enum.

    ``x_fd`` defaults to F_d / k_e (the known environment).
    """
    c, e = scn.controller, scn.environment
    xd = [float(v) for v in scn.trajectory.polynomial()]
    if len(xd) > _NXD:
        raise ValueError(f"x_d of degree {len(xd) - 1} > {_NXD - 1}")
    xd += [0.0] * (_NXD - len(xd))
    x_fd = c.force_desired / e.stiffness if x_fd is None else x_fd
    return np.array([c.mass, c.kp1, c.kd, c.kp2, c.bf, c.lam, c.bv_max, c.force_desired,
                     e.stiffness, e.damping, x_fd, scn.actuator.max_speed, *xd], dtype=float)


def _ptr(a: np.ndarray):
    if a.dtype != np.float64 or not a.flags.c_contiguous:
        raise TypeError("expected a contiguous float64 array")
    return a.ctypes.data_as(_DBL)


class CompiledPeers:
    """The compiled library with NumPy-facing wrappers (see the module docstring)."""

    def __init__(self, so: ctypes.CDLL) -> None:
        self.so = so
        so.zoh_force.restype = ctypes.c_long
        so.zoh_force.argtypes = [ctypes.c_long, ctypes.c_long, ctypes.c_double, ctypes.c_double, _DBL, _DBL,
                                 _DBL, ctypes.c_int, _DBL]
        so.speed_loop.restype = ctypes.c_long
        so.speed_loop.argtypes = [ctypes.c_long, ctypes.c_double, ctypes.c_double, ctypes.c_double, _DBL, _DBL,
                                  ctypes.c_int, _DBL, _DBL, _DBL, _DBL, ctypes.c_long,
                                  ctypes.POINTER(ctypes.c_long)]

    def zoh_force(self, k0: int, n: int, T: float, limit: float, x: float, v: float, phi: np.ndarray,
                  p: np.ndarray, contact: bool) -> tuple[int, float, float, np.ndarray]:
        """Periods k0 .. k0+n−1 of the ZOH force loop in one region (``phi``: the 3×3
        ZOH map over T). Returns the periods done, the final x, ẋ and the samples
        (rows t, x, ẋ, F_c, mode, b_v)."""
        xv = np.array([x, v])
        out = np.empty((n, 6))
        done = self.so.zoh_force(k0, n, T, limit, _ptr(xv), _ptr(np.ascontiguousarray(phi[:2, :3])),
                                 _ptr(p), int(contact), _ptr(out))
        return done, float(xv[0]), float(xv[1]), out[:done]

    def speed_loop(self, n: int, T: float, t_end: float, limit: float, x: float, v: float, p: np.ndarray,
                   learner: tuple[float, float, float, float, float] | None, max_events: int) -> dict:
        """The speed-mode loop from t = 0 (ideal actuator, no delay). ``learner`` is
        (k0, b0, p0_k, p0_b, k_min) for the LS learner, or None for the known
        environment. Returns a dict: periods, x, xdot, k (the learner's last k̂),
        events (times), samples (rows t, x, ẋ, v_ref, mode, b_v, F_c)."""
        learn = learner is not None
        lp = np.array(learner if learn else (0.0, 0.0, 1.0, 1.0, 1.0), dtype=float)
        k_start = max(lp[0], lp[4]) if learn else p[P_KE]
        st = np.array([x, v, v, float(x >= 0.0), float(x >= 0.0), p[P_FD] / k_start])
        S = np.array([0.0] * 5 + [lp[0], lp[1]])
        out, ev, n_ev = np.empty((n, 7)), np.empty(max_events), ctypes.c_long(0)
        done = self.so.speed_loop(n, T, t_end, limit, _ptr(st), _ptr(p), int(learn), _ptr(lp), _ptr(S),
                                  _ptr(out), _ptr(ev), max_events, ctypes.byref(n_ev))
        return {"periods": done, "x": float(st[0]), "xdot": float(st[1]), "k": float(S[5]),
                "events": ev[:n_ev.value].copy(), "samples": out[:done]}


def build() -> CompiledPeers | None:
    """Compile :data:`SOURCE` with ``gcc -O2 -shared -fPIC`` in a temporary directory and
    load it; None when no C compiler is found."""
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        return None
    with tempfile.TemporaryDirectory(prefix="semidamp-bench-") as tmp:
        src, lib = Path(tmp) / "peers.c", Path(tmp) / "libpeers.so"
        src.write_text(SOURCE)
        subprocess.run([cc, "-O2", "-shared", "-fPIC", "-o", str(lib), str(src), "-lm"], check=True)
        so = ctypes.CDLL(str(lib))        # stays mapped after the directory is removed
    return CompiledPeers(so)
