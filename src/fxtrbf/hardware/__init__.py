"""The hardware layer: driving a torque-controlled arm, real or simulated, behind a safety layer.

:mod:`.interface` (what fxtrbf needs of a robot: state, command, limits, whether it adds
gravity), :mod:`.safety` (effort clip, torque-rate limit, guards, watchdog, controlled stop),
:mod:`.drive` (one loop over any interface, recording a :class:`~fxtrbf.sim.result.Result`),
:mod:`.simulated` (a plant of :mod:`fxtrbf.sim` behind the interface), :mod:`.franka` (a Franka
FR3 through libfranka's protocol with franky-control) and :mod:`.franky_sim` (the MuJoCo FR3
that speaks that protocol, as a process of its own). It imports the layers below it; the
``fxtrbf drive`` command (:mod:`fxtrbf.app.drive`) sits on top. See docs/hardware.md.
"""
