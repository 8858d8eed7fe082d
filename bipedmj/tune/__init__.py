"""The optimisation the paper calls for: its muscle's activation parameters "have to be fine
tuned -- for instance by an optimization tool" (Sect. 2.3).

* :mod:`.space` -- the searched parameters and their physiological bounds;
* :mod:`.objective` -- one candidate's coarse Fig. 5 grid and its scores (pure functions);
* :mod:`.search` -- the derivative-free global search (scipy's differential evolution),
  resumable from its evaluation log, with its history as a labelled dataset.
"""

#: the scores a search can maximise, by name (kept here: the CLI reads them without the
#: scientific imports)
OBJECTIVES = {
    "area": "the area Fig. 5(e, f) fills: grid cells whose 100 s run ends on a periodic "
            "orbit or next to one x cell area (m/s x deg)",
    "stable_area": "stable area: grid cells whose 100 s run converges to a period-1 orbit x "
                   "cell area (m/s x deg)",
    "vmax": "the fastest stable orbit: largest touchdown speed (m/s) of a period-1 orbit "
            "that a run converges to, or that a surviving run ends next to with Floquet "
            "multipliers inside the unit circle",
    "basin": "the widest basin: most initial speeds v0 at one phi0 that reach one and the "
             "same orbit, x the v0 spacing (m/s)",
}
