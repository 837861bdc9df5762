"""Where a figure may go and how it is saved: one place for every plot module (sim, validate, report).

A bottom module (it imports only errors and docfile), so the plot modules of every layer can use it.
"""

from __future__ import annotations

from pathlib import Path

from .docfile import check_output_path
from .errors import OutputError

__all__ = ["PLOT_SUFFIXES", "check_plot_path", "save_figure"]

PLOT_SUFFIXES = (".png", ".svg", ".pdf")


def check_plot_path(path) -> Path:
    """``path`` as a Path if a figure can be saved there (.png/.svg/.pdf, existing directory).

    The CLI calls it before the work, so that a mistyped ``--plot`` fails at once.
    """
    return check_output_path(path, "plot", PLOT_SUFFIXES)


def save_figure(fig, path, *, dpi: int) -> Path:
    """Save ``fig`` to ``path`` at ``dpi`` and release it.

    Raises
    ------
    OutputError
        The file cannot be written (permission, a directory in the way, a full disk), with the
        path and the system's reason.
    """
    path = Path(path)
    try:
        fig.savefig(path, dpi=dpi)
    except OSError as exc:
        raise OutputError(f"plot {path}: cannot write it ({exc.strerror or exc})") from None
    finally:
        # a pyplot figure stays registered (memory) until closed; a bare Figure is not registered
        if getattr(fig, "number", None) is not None:
            import matplotlib.pyplot as plt

            plt.close(fig)
    return path
