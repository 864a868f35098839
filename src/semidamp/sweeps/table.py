"""The columns of a sweep's table and how one run fills its row.

Every :func:`~semidamp.contact_metrics` key is a column; figures that are None for a
run (no contact, never settled) are NaN, ``contact_losses`` included (a float column,
so that a run without contact has no count). ``refined``, ``success`` and ``stable``
are booleans; ``message`` says why a run failed.
"""

from __future__ import annotations

import numpy as np

from ..analysis.metrics import METRIC_KEYS, RESOLUTION_KEYS

__all__ = ["COLUMNS", "BOOL_COLUMNS", "empty_columns", "store_row", "frame", "write_table"]

#: Columns after the varied keys, in order.
COLUMNS = METRIC_KEYS + RESOLUTION_KEYS + ("success", "message", "stable", "spectral_radius")
#: The boolean columns.
BOOL_COLUMNS = ("refined", "success", "stable")


def empty_columns(n: int) -> dict[str, np.ndarray]:
    """Columns for ``n`` rows: NaN floats, False booleans, empty messages."""
    cols: dict[str, np.ndarray] = {}
    for k in COLUMNS:
        if k in BOOL_COLUMNS:
            cols[k] = np.zeros(n, dtype=bool)
        elif k == "message":
            cols[k] = np.full(n, "", dtype=object)
        else:
            cols[k] = np.full(n, np.nan)
    return cols


def store_row(cols: dict[str, np.ndarray], i: int, metrics, success: bool, message: str, stable,
              spectral_radius) -> None:
    """Write one run's figures into row ``i``.

    Parameters
    ----------
    cols : dict of str to ndarray
        From :func:`empty_columns`.
    i : int
        Row.
    metrics : dict or None
        :func:`~semidamp.contact_metrics` of the run (None: the run could not start).
    success : bool
    message : str
    stable : bool or None
        The stability verdict (None: unknown, stored False).
    spectral_radius : float or None
        Largest spectral radius over the modes (None for continuous control: NaN).
    """
    for k, v in (metrics or {}).items():
        if k in cols:
            cols[k][i] = np.nan if v is None else v
    cols["success"][i] = bool(success)
    cols["message"][i] = str(message)
    cols["stable"][i] = bool(stable)
    cols["spectral_radius"][i] = np.nan if spectral_radius is None else spectral_radius


def frame(keys, points: np.ndarray, cols: dict[str, np.ndarray], attrs: dict | None = None):
    """The sweep's ``pandas.DataFrame``: the varied keys, then :data:`COLUMNS`.

    Parameters
    ----------
    keys : sequence of str
    points : ndarray, shape (n, len(keys))
    cols : dict of str to ndarray
    attrs : dict, optional
        Stored in ``DataFrame.attrs`` (scenario, seed, backend, and the keys on a log or a
        linear scale: ``log_axes``, ``linear_axes``).
    """
    import pandas as pd
    data = {k: points[:, j] for j, k in enumerate(keys)}
    data.update((k, cols[k]) for k in COLUMNS)
    df = pd.DataFrame(data)
    df["message"] = df["message"].astype(str)
    df.attrs.update(attrs or {})
    return df


def write_table(df, path) -> None:
    """Write the table to ``path`` (``.csv`` or ``.parquet``, by extension) atomically:
    to a temporary file beside it, renamed at the end, so a failed write leaves nothing.

    Parameters
    ----------
    df : pandas.DataFrame
    path : str or Path
    """
    import os
    from pathlib import Path
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        if path.suffix.lower() == ".parquet":
            df.to_parquet(tmp, index=False)
        else:
            df.to_csv(tmp, index=False)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
