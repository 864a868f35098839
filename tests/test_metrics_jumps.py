"""A peak of F next to a velocity jump is a one-sided limit, found exactly.

The ideal speed-mode follower (lag 0 without an acceleration limit, the ``ur10-*``
scenarios' robot) jumps to the reference velocity at every sample, so F = k_e x + b_e ẋ
jumps there, and its supremum next to a jump is the left limit k_e x_{j+1} + b_e ẋ_j of
the grid interval before it (x is continuous; ẋ is held over the interval). The oracle
is that formula on the logged rows themselves.
"""

import numpy as np

import semidamp as sd


def _exact_sup(res) -> float:
    """The largest F of the contact segments over their rows and the left limits of their
    grid intervals."""
    best = -np.inf
    for seg in res.segments:
        if not seg.contact or len(seg.t) < 2:
            continue
        x, v = seg.z[:, 0], seg.z[:, 1]
        best = max(best, float(np.max(seg.ke * x + seg.be * v)), float(np.max(seg.ke * x[1:] + seg.be * v[:-1])))
    return best


def test_the_peak_next_to_a_jump_is_the_left_limit():
    for name in ("ur10-balloon-bf50", "ur10-balloon-semiactive", "ur10-balloon-bf500"):
        scn = sd.load_scenario(name, {"sim.duration": 0.8})
        res = sd.simulate(scn)
        m = sd.contact_metrics(res)
        sup = _exact_sup(res)
        assert sup > float(np.max(sd.as_log(res).force)) + 1e-6      # the limit is above every sample
        assert abs(m["peak_force_N"] - sup) <= 1e-12 * sup, (name, m["peak_force_N"], sup)
        t = m["peak_time_s"]
        assert abs(t / scn.controller.period - round(t / scn.controller.period)) < 1e-9   # at a sample instant


def _exact_settled_at(res, fd: float, band: float) -> float:
    """The last instant with |F − F_d| > band, from the rows of a lag-0 run: F is linear in
    t on each grid interval (ẋ held), so the exit from the band after the last bad row is
    a linear root; a bad left limit alone at a row means F jumped into the band there."""
    last = None                                   # (t, kind, data) of the last bad instant
    for seg in res.segments:
        if not seg.contact or len(seg.t) < 2:
            continue
        t, x, v = seg.t, seg.z[:, 0], seg.z[:, 1]
        F = seg.ke * x + seg.be * v
        for k in range(len(t)):
            if k > 0 and t[k] > t[k - 1] and abs(seg.ke * x[k] + seg.be * v[k - 1] - fd) > band:
                last = (t[k], "left", None)
            if abs(F[k] - fd) > band:
                last = (t[k], "row", (seg, k))
    t_bad, kind, data = last
    if kind == "left":
        return t_bad
    seg, k = data
    F0 = seg.ke * seg.z[k, 0] + seg.be * seg.z[k, 1]
    level = fd + band if F0 > fd else fd - band
    return seg.t[k] + (level - F0) / (seg.ke * seg.z[k, 1])          # F(t) = F0 + k_e ẋ_k (t − t_k)


def test_settling_counts_the_instant_just_before_a_jump_into_the_band():
    from semidamp.analysis.metrics import SETTLING_BAND
    for name in ("ur10-balloon-bf50", "ur10-balloon-semiactive"):
        scn = sd.load_scenario(name, {"estimator.method": "none"})
        res = sd.simulate(scn)
        m = sd.contact_metrics(res)
        fd = scn.controller.force_desired
        want = _exact_settled_at(res, fd, SETTLING_BAND * fd)
        assert m["settled_at_s"] is not None and abs(m["settled_at_s"] - want) <= 1e-9 * want, (name, m, want)


def test_the_peak_is_the_supremum_on_every_follower_run():
    # rows and left limits, however far from a prominent grid peak (a short contact phase, a
    # left limit two intervals before the grid peak, a diverging run's last contact)
    from tests.test_batch_speed import follower_scenarios
    for scn in follower_scenarios(25):
        res = sd.simulate(scn)
        peak = sd.contact_metrics(res)["peak_force_N"]
        if peak is None:
            continue
        sup = _exact_sup(res)
        assert abs(peak - sup) <= 1e-12 * abs(sup), (scn.name, peak, sup)
