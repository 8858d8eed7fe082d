"""The reproduction of the paper's claims.

* :mod:`.plan` -- the studies (named sweeps) and their grids, quick and full;
* :mod:`.claims` -- each claim as a pure function of datasets -> verdict record;
* :mod:`.report` -- the writer of REPRODUCTION.md from those records;
* :mod:`.run` -- runs the studies, draws the figures, writes the report.
"""

from .run import Reproduction, reproduce

__all__ = ["Reproduction", "reproduce"]
