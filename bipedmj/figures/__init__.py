"""Figures of the paper (Fig. 3, 4, 5) and beyond, rendered from saved sweep files.

* :mod:`.laws` -- Fig. 3 and 4, pure functions of the default parameters;
* :mod:`.maps` -- Fig. 5, the multiplier map and Fig. 5 by both engines, from sweep files;
* :mod:`.studies` -- the knee-stiffness sensitivity and the mass study;
* :mod:`.common` -- style, outcome colours, data loading.

To change a figure, change its function; :func:`make_figure` is the one entry point.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

from ..errors import InputError
from .laws import fig3, fig4
from .maps import engines, fig5, multipliers
from .studies import basins, mass, nu, robustness, sensitivity

FIGURES = {"fig3": fig3, "fig4": fig4, "fig5": fig5, "multipliers": multipliers,
           "sensitivity": sensitivity, "mass": mass, "engines": engines, "nu": nu,
           "robustness": robustness, "basins": basins}


def make_figure(name: str, data: Sequence[str], out: str, *, keep: bool = False,
                dpi: float | None = None):
    """Render figure ``name`` from the sweep files ``data`` into ``out`` (.png, .pdf, .svg),
    at ``dpi`` (default the house style's 200).

    Returns ``out``, or with ``keep`` the matplotlib Figure (for tests and notebooks).
    """
    import matplotlib

    from .common import STYLE

    if name not in FIGURES:
        raise InputError(f"unknown figure {name!r}; choose one of {', '.join(FIGURES)}")
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        raise InputError(f"output directory {parent} does not exist")
    with matplotlib.rc_context({**STYLE, **({"savefig.dpi": dpi} if dpi else {})}):
        fig = FIGURES[name](out, list(data))
    return fig if keep else out
