"""The simulation layer: references, sensing, disturbances, the integrator and both closed loops.

:func:`.simulator.simulate` closes the loop between a plant of :mod:`fxtrbf.robot` and a
controller of :mod:`fxtrbf.control` and returns a :class:`.result.Result`. It imports the robot
and control layers and the top-level modules, never the analysis or application layers.
"""
