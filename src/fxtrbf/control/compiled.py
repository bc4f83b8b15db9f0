"""What a controller hands the compiled closed loop: its law's kernel and the arrays it works on.

A controller whose law is one compiled tick (:func:`~fxtrbf.control.sliding_mode.sliding_mode_tick`
for every sliding-mode controller, presets included; :func:`~fxtrbf.control.ctc.ctc_tick`)
returns a :class:`CompiledLaw` from ``compiled_law()``; :mod:`fxtrbf.sim.closed_loop` then runs that very
kernel on the controller's own arrays (its weights and outputs change in place, as in the
Python loop). Each kernel writes three rows of ``out``: the sliding variable ``s``, the reference
acceleration ``a_ref`` and a torque term; the torque is ``rnea(q, v, a_ref) + out[2]`` on the
nominal model, or ``out[2]`` for a model-free law.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

#: Kernel codes of :attr:`CompiledLaw.code`.
SLIDING_MODE, CTC = 0, 1


class CompiledLaw(NamedTuple):
    """A controller's tick as the compiled loop runs it.

    Attributes:
        code: :data:`SLIDING_MODE` or :data:`CTC`.
        uses_model: Whether the torque adds the nominal ``rnea(q, v, a_ref)``.
        scalars: The kernel's scalar settings.
        gains: Its per-joint gains, one row each.
        network_map, centres, inverse_two_b2, weights, phi: The RBF network's arrays (empty
            without one); ``weights`` and ``phi`` change in place.
        out: The kernel's output rows (``s``, ``a_ref``, torque term, ...), changed in place.
    """

    code: int
    uses_model: bool
    scalars: np.ndarray
    gains: np.ndarray
    network_map: np.ndarray
    centres: np.ndarray
    inverse_two_b2: np.ndarray
    weights: np.ndarray
    phi: np.ndarray
    out: np.ndarray


def compiled_law(code: int, uses_model: bool, *, gains: np.ndarray, out: np.ndarray,
                 scalars: np.ndarray | None = None,
                 network: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]
                 | None = None) -> CompiledLaw:
    """A :class:`CompiledLaw` (an empty network when ``network`` is omitted).

    ``network`` is ``(network_map, centres, inverse_two_b2, weights, phi)``.
    """
    n = out.shape[1]
    if network is None:
        network = (np.zeros((3, 5 * n)), np.zeros((0, 5 * n)), np.ones(0), np.zeros((0, n)),
                   np.zeros(0))
    network_map, centres, inverse_two_b2, weights, phi = network
    return CompiledLaw(code, uses_model, np.zeros(1) if scalars is None else scalars, gains,
                       network_map, centres, inverse_two_b2, weights, phi, out)
