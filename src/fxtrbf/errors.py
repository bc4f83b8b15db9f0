"""The exceptions fxtrbf raises.

Every error a user can cause derives from :class:`FxtrbfError`, and from the built-in exception a
Python user would expect (``ValueError``, ``FileNotFoundError``, ...), so ``except ValueError`` keeps
working. Messages say what is wrong and how to fix it.
"""

from __future__ import annotations

from typing import Any


class FxtrbfError(Exception):
    """Base class of every fxtrbf error."""


class ModelError(FxtrbfError, ValueError):
    """A robot description that fxtrbf cannot use (malformed URDF, unsupported joint, ...)."""


class RobotNotFound(FxtrbfError, LookupError):
    """An unknown robot name; the message lists the valid ones."""


class LinkNotFound(FxtrbfError, LookupError):
    """A link, joint or frame name that the model does not have; the message lists the valid ones."""


class InvalidState(FxtrbfError, ValueError):
    """A state or torque vector of the wrong shape, or with NaN or inf entries."""


class InvalidParameter(FxtrbfError, ValueError):
    """A gain or setting outside its valid range; the message names the parameter and the range."""


class InvalidScenario(FxtrbfError, ValueError):
    """A scenario or campaign file with an unknown key, a wrong type or a value out of range."""


class ResultFileError(FxtrbfError, ValueError):
    """A result file that is missing, truncated, or of another format version."""


class OutputExists(FxtrbfError, FileExistsError):
    """An output path that already holds files which would be overwritten."""


class CampaignDatabaseError(FxtrbfError, ValueError):
    """A campaign database that is missing, corrupt, foreign, or of another campaign."""


class OutputNotWritable(FxtrbfError, PermissionError):
    """An output folder that cannot be created or written."""


class IncompleteOutput(FxtrbfError, ValueError):
    """An output folder whose run did not finish (no manifest) or whose files changed since."""


class ViewerError(FxtrbfError, RuntimeError):
    """The live viewer's server cannot start (the address cannot be listened on, a timeout)."""


class RobotUnreachable(FxtrbfError, ConnectionError):
    """A robot that cannot be connected to (nothing listens at the address, a refused login)."""


class RobotConnectionLost(FxtrbfError, ConnectionError):
    """A robot whose connection broke during a motion; the drive loop records it and stops."""


class MissingExtra(FxtrbfError, ImportError):
    """An optional dependency that is not installed; the message gives the ``pip install``."""


class SimulationDiverged(FxtrbfError, RuntimeError):
    """A closed-loop run whose state became non-finite or whose error passed its bound.

    Attributes:
        result: The record up to (and including) the last finite sample, a
            :class:`fxtrbf.sim.result.Result`.
    """

    def __init__(self, message: str, result: Any) -> None:
        super().__init__(message)
        self.result = result
