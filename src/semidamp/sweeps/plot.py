"""Figures of a sweep's table: a heat map over a two-key grid, else a scatter plot."""

from __future__ import annotations

import numpy as np

__all__ = ["plot_table", "axis_scales", "colour_norm"]


def _log_axis(values: np.ndarray) -> bool:
    """True when the values span more than a decade and are all positive."""
    v = values[np.isfinite(values)]
    return len(v) > 1 and v.min() > 0 and v.max() / v.min() > 10.0


def axis_scales(df, keys) -> list[bool]:
    """Log (True) or linear (False) for each key's axis: as its range or grid was given
    (``df.attrs["log_axes"]``, ``["linear_axes"]``, which :func:`semidamp.sweep` sets), else
    log when its values are positive and span more than a decade.

    Parameters
    ----------
    df : pandas.DataFrame
        A sweep's table.
    keys : sequence of str
        Varied keys (columns of ``df``).
    """
    log, lin = set(df.attrs.get("log_axes", ())), set(df.attrs.get("linear_axes", ()))
    return [k in log or (k not in lin and _log_axis(df[k].to_numpy(dtype=float))) for k in keys]


def colour_norm(z: np.ndarray):
    """A logarithmic colour scale (``matplotlib.colors.LogNorm``) when the finite values
    of the metric are positive and span more than two decades (a diverging run's peak
    force beside converging ones), else None (linear).

    Parameters
    ----------
    z : ndarray
        The metric's values (NaN for undefined).
    """
    v = z[np.isfinite(z)]
    if len(v) > 1 and v.min() > 0 and v.max() / v.min() > 100.0:
        from matplotlib.colors import LogNorm
        return LogNorm(vmin=float(v.min()), vmax=float(v.max()))
    return None


def plot_table(df, keys, metric: str, path, *, title: str = "") -> None:
    """Save a PNG of ``metric`` over the varied keys.

    Two keys on a full grid give a heat map; otherwise a scatter of the first two keys
    coloured by the metric (one key: the metric against it). Runs where the metric is
    undefined (NaN) are grey crosses; unstable runs (``stable`` False) are circled in
    the scatter. Axes follow :func:`axis_scales`, colours :func:`colour_norm` (and a
    one-key plot's metric axis is logarithmic where that would be).

    Parameters
    ----------
    df : pandas.DataFrame
        A sweep's table.
    keys : sequence of str
        The varied keys (columns of ``df``).
    metric : str
        A column of ``df``.
    path : str or Path
        PNG file.
    title : str
        Figure title.
    """
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    z = df[metric].to_numpy(dtype=float)
    logs = axis_scales(df, keys[:2])
    norm = colour_norm(z)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if len(keys) == 1:
        x = df[keys[0]].to_numpy(dtype=float)
        order = np.argsort(x, kind="stable")
        ax.plot(x[order], z[order], ".-")
        ax.set_xlabel(keys[0])
        ax.set_ylabel(metric)
        if logs[0]:
            ax.set_xscale("log")
        if norm is not None:
            ax.set_yscale("log")
    else:
        x, y = (df[k].to_numpy(dtype=float) for k in keys[:2])
        ux, uy = np.unique(x), np.unique(y)
        if len(keys) == 2 and len(ux) * len(uy) == len(df) and len(ux) > 1 and len(uy) > 1:
            Z = np.full((len(uy), len(ux)), np.nan)
            Z[np.searchsorted(uy, y), np.searchsorted(ux, x)] = z
            mesh = ax.pcolormesh(ux, uy, np.ma.masked_invalid(Z), shading="nearest", norm=norm)
        else:
            ok = np.isfinite(z)
            mesh = ax.scatter(x[ok], y[ok], c=z[ok], s=12, norm=norm)
            ax.scatter(x[~ok], y[~ok], marker="x", c="0.6", s=12, label=f"{metric} undefined")
            if "stable" in df:
                bad = ~df["stable"].to_numpy(dtype=bool)
                ax.scatter(x[bad], y[bad], facecolors="none", edgecolors="r", s=30, lw=0.6, label="predicted unstable")
            if (~ok).any() or ("stable" in df and bad.any()):
                ax.legend(fontsize=7, loc="best")
        fig.colorbar(mesh, ax=ax, label=metric)
        ax.set_xlabel(keys[0])
        ax.set_ylabel(keys[1])
        if logs[0]:
            ax.set_xscale("log")
        if logs[1]:
            ax.set_yscale("log")
    ax.set_title(title or metric, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
