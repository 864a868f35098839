"""The figures of one run, written from its accumulated state (:mod:`~semidamp.batch.accum`).

:func:`finish` closes the run's open contact phase and writes its figures into a row of
:data:`~semidamp.batch.accum.N_OUT` values, in the order of ``METRIC_KEYS`` and then
``resolution_s``, ``force_resolution_N`` (the ``O_*`` indices below), NaN for None.
"""

from __future__ import annotations

import math

from . import accum as A
from ._jit import borrowed

__all__ = ["finish"]


#: Order of the figures :func:`finish` writes: ``METRIC_KEYS`` then ``resolution_s``,
#: ``force_resolution_N``.
(O_FC, O_VFC, O_PEAK, O_POST, O_XMAX, O_OVER, O_SETTLE, O_LOSSES, O_AIR, O_FINAL, O_RMS, O_ENERGY, O_PEAK_T,
 O_SETTLED, O_REL, O_LAST, O_RES_T, O_RES_F) = range(A.N_OUT)


@borrowed
def finish(S, stack, out):
    """Close the run and write its figures into ``out`` (``N_OUT`` values, NaN for None)."""
    if S[A.PH_ON] == 1.0:
        A._end_phase(S, stack)
    nan = math.nan
    for i in range(out.shape[0]):
        out[i] = nan
    fd, tfc, t_end = S[A.FD], S[A.TFC], S[A.T_END]
    out[O_FINAL] = S[A.FINAL_F]
    out[O_ENERGY] = S[A.ENERGY]
    out[O_RES_T] = S[A.RES_T]
    out[O_RES_F] = S[A.RES_F]
    if not math.isnan(tfc):
        out[O_FC], out[O_VFC] = tfc, S[A.VFC]
        out[O_PEAK] = S[A.PEAK]
        out[O_POST] = S[A.POST] if S[A.POST] > -math.inf else nan
        out[O_XMAX] = S[A.XMAX]
        out[O_OVER] = (S[A.PEAK] - fd) / fd * 100.0
        out[O_LOSSES] = S[A.NREL]
        air = S[A.AIR]
        if not math.isnan(S[A.AIR_REL]):
            air += t_end - S[A.AIR_REL]
        out[O_AIR] = air
        if t_end - tfc > 0.0:
            out[O_RMS] = math.sqrt(max(S[A.SQ], 0.0) / (t_end - tfc))
        out[O_PEAK_T] = S[A.PEAK_T]
        settled = tfc if S[A.ST_ANY] == 0.0 else (nan if S[A.ST_PEND] == 1.0 else S[A.SETTLED])
        out[O_SETTLED] = settled
        out[O_SETTLE] = settled - tfc
        out[O_REL] = S[A.FIRST_REL]
        out[O_LAST] = (tfc if math.isnan(S[A.LAST_CON]) else S[A.LAST_CON]) if S[A.INCON] == 1.0 else nan
    if S[A.CERT] < A._PROM * S[A.FSCALE]:
        S[A.FALLBACK] = max(S[A.FALLBACK], 5.0)
    for i in range(out.shape[0]):
        if not math.isfinite(out[i]):
            out[i] = nan
