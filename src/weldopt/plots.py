"""Matplotlib figures written as PNG files (the Agg backend; matplotlib is imported lazily)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from .jacobian_check import JacobianCheck

__all__ = ["new_figure", "save_figure", "plot_jacobian_check"]


def new_figure(nrows: int = 1, ncols: int = 1, **kwargs: Any) -> tuple[Any, Any]:
    """A figure and its axes on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt.subplots(nrows, ncols, **kwargs)


def save_figure(fig: Any, path: str | Path) -> Path:
    """Write ``fig`` to ``path`` (PNG, 120 dpi), atomically, and close it."""
    import matplotlib.pyplot as plt

    from .io import atomic_path

    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, bbox_inches="tight", format="png")
    plt.close(fig)
    return path


def plot_jacobian_check(check: JacobianCheck, path: str | Path) -> Path:
    """Error of the numeric Jacobian against the step: median and range over configurations."""
    fig, ax = new_figure(figsize=(7, 4.5))
    reg = check.sweep[check.regular]
    ax.fill_between(check.steps, reg.min(axis=0), reg.max(axis=0), alpha=0.25, label="min-max")
    ax.loglog(check.steps, np.median(reg, axis=0), "o-", label="median")
    ax.axvline(check.best_step, color="k", ls="--", lw=1, label=f"best step {check.best_step:.0e}")
    ax.set_xlabel("finite-difference step Δ [rad]")
    ax.set_ylabel("max |J_analytic − J_numeric|")
    ax.set_title(f"Central differences vs analytic Jacobian ({int(check.regular.sum())} configurations)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return save_figure(fig, path)
