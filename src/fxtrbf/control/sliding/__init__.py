"""Composable sliding-mode design: surfaces, reaching laws and compensators swapped in one line.

::

    from fxtrbf.control import SlidingMode
    from fxtrbf.control.sliding import surfaces, reaching_laws, compensators

    controller = SlidingMode(robot, surface=surfaces.NonsingularTerminal(beta=5.0),
                             reaching=reaching_laws.SuperTwisting(k1=6.0, k2=20.0),
                             compensator="nominal")   # a name takes the part's defaults

One concept per module: :mod:`.surfaces`, :mod:`.reaching_laws`, :mod:`.compensators`, and
:mod:`.composition` (the three together with a gain scaling, and the rules that make a
combination valid). Each part is a frozen dataclass with its equation and citation and a
compiled per-joint kernel; the controller's one compiled tick is
:func:`fxtrbf.control.sliding_mode.sliding_mode_tick`. See docs/compositions.md.
"""

from . import compensators, reaching_laws, surfaces
from .compensators import COMPENSATORS
from .composition import Composition
from .reaching_laws import REACHING_LAWS
from .surfaces import SURFACES

__all__ = ["COMPENSATORS", "REACHING_LAWS", "SURFACES", "Composition", "compensators",
           "reaching_laws", "surfaces"]
