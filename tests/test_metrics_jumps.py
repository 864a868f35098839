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
    for name in ("ur10-balloon-bf50", "ur10-balloon-semiactive"):
        scn = sd.load_scenario(name, {"sim.duration": 0.8})
        res = sd.simulate(scn)
        m = sd.contact_metrics(res)
        sup = _exact_sup(res)
        assert sup > float(np.max(sd.as_log(res).force)) + 1e-6      # the limit is above every sample
        assert abs(m["peak_force_N"] - sup) <= 1e-12 * sup, (name, m["peak_force_N"], sup)
        t = m["peak_time_s"]
        assert abs(t / scn.controller.period - round(t / scn.controller.period)) < 1e-9   # at a sample instant
