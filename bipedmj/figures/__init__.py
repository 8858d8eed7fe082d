"""Figures of the paper (Fig. 3, 4, 5) and beyond, rendered from saved sweep files.

* :mod:`.laws` -- Fig. 3 and 4, pure functions of the default parameters;
* :mod:`.maps` -- Fig. 5, the multiplier map and Fig. 5 by both engines, from sweep files;
* :mod:`.studies` -- the knee-stiffness sensitivity and the mass study;
* :mod:`.common` -- style, outcome colours, data loading.

To change a figure, change its function; :func:`make_figure` is the one entry point.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Sequence

from ..errors import InputError
from .bifurcation import bifurcation
from .laws import fig3, fig4, grf
from .maps import engines, fig5, multipliers
from .studies import basins, mass, nu, robustness, sensitivity

FIGURES = {"fig3": fig3, "fig4": fig4, "fig5": fig5, "multipliers": multipliers,
           "sensitivity": sensitivity, "mass": mass, "engines": engines, "nu": nu,
           "robustness": robustness, "basins": basins, "grf": grf,
           "bifurcation": bifurcation}


#: image formats a figure is written in, by file extension: matplotlib's Agg canvas formats
#: except pgf (it needs a LaTeX installation)
EXCLUDED_FORMATS = ("pgf",)
#: the format of an output named without an extension (matplotlib's savefig.format default)
DEFAULT_FORMAT = "png"


def image_formats() -> tuple[str, ...]:
    """The extensions (without the dot) :func:`make_figure` writes."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    return tuple(sorted(f for f in FigureCanvasAgg.get_supported_filetypes()
                        if f not in EXCLUDED_FORMATS))


def output_path(out: str | os.PathLike) -> str:
    """The file a figure named ``out`` is written to: ``out`` itself, or ``out.png`` when it
    has no extension. InputError, before anything is drawn, for an unsupported extension, a
    directory, or a missing parent directory."""
    out = os.fspath(out)
    if os.path.isdir(out):
        raise InputError(f"output {out!r} is a directory")
    ext = os.path.splitext(out)[1]
    if not ext:
        out = f"{out}.{DEFAULT_FORMAT}"
    elif ext[1:].lower() not in image_formats():
        raise InputError(f"unsupported image format {ext!r} of output {out!r}; use one of "
                         + ", ".join("." + f for f in image_formats()))
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        from ..files import missing_folder

        raise InputError(f"output directory: {missing_folder(parent)}")
    return out


def make_figure(name: str, data: Sequence[str], out: str, *, keep: bool = False,
                dpi: float | None = None, options: dict | None = None):
    """Render figure ``name`` from the sweep files ``data`` into ``out`` (an image format of
    :func:`image_formats`, by extension; ``out.png`` if it has none), at ``dpi`` (default the
    house style's 200). The file appears only when complete: it is written under a
    temporary name next to it and renamed, and nothing is left behind on an error.

    Returns the path written, or with ``keep`` the matplotlib Figure (for tests and
    notebooks). ``options`` go to the figure's function (fig5: ``boundaries``).
    """
    import matplotlib

    from .common import STYLE

    if name not in FIGURES:
        raise InputError(f"unknown figure {name!r}; choose one of {', '.join(FIGURES)}")
    out = output_path(out)
    from ..files import temp_beside

    tmp = temp_beside(out, os.path.splitext(out)[1])
    try:
        with matplotlib.rc_context({**STYLE, **({"savefig.dpi": dpi} if dpi else {})}):
            fig = FIGURES[name](tmp, list(data), **(options or {}))
        os.replace(tmp, out)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return fig if keep else out
