"""The analysis layer: what reads a :class:`~fxtrbf.sim.result.Result`.

:mod:`.metrics` (pure functions of a run), :mod:`.plots` (matplotlib figures),
:mod:`.playback` (meshcat replays, live or as HTML) and :mod:`.viewer_server` (meshcat's server
on one address). It imports the layers below it (robot, control, sim), never the application.
"""
