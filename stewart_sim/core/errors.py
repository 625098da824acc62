"""The errors stewart-sim raises on purpose: one family under ``StewartError``.

Each keeps the standard base a caller may already catch (``ValueError`` for bad input,
``FloatingPointError`` for a run or a result that is not finite, ``RuntimeError`` for stale
generated code), and carries what caused it as an attribute: ``ArgumentError.argument`` names
the argument or field (``"dt"``, ``"Params.platform_mass"``, ``"ComputedTorque.kp"``), which
``stewart_sim.app.config`` maps to the TOML key.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "Terminated",
    "StewartError",
    "ArgumentError",
    "NonFiniteError",
    "ConfigError",
    "SimulationError",
    "StaleGeneratedCode",
]


class StewartError(Exception):
    """The base of every error stewart-sim raises on purpose."""


class ArgumentError(StewartError, ValueError):
    """A bad argument, found where it enters.

    Parameters
    ----------
    argument : str
        The argument or field that is refused: a parameter's name (``"dt"``), or
        ``"<Class>.<field>"`` for a field of a parameter object (``"Params.platform_mass"``).
    message : str
        What is wrong with it, naming it.
    """

    def __init__(self, argument: str, message: str) -> None:
        super().__init__(message)
        self.argument = argument

    @property
    def field(self) -> str:
        """The field of ``argument`` without its class (``"platform_mass"``), or the argument."""
        return self.argument.rsplit(".", 1)[-1]


class NonFiniteError(StewartError, FloatingPointError):
    """A result that would not be finite (a pose out of reach, rates that overflow): refused
    rather than returned.

    Parameters
    ----------
    argument : str
        The input that led there (e.g. ``"x"``); kept as ``argument``.
    message : str
        What is not finite, and where.
    """

    def __init__(self, argument: str, message: str) -> None:
        super().__init__(message)
        self.argument = argument


class ConfigError(StewartError, ValueError):
    """A TOML run description that cannot be run; the message names the file and the key.

    Parameters
    ----------
    message : str
        What is wrong, naming the file and the key.
    path : str or path-like, optional
        The file, where known; kept as ``path``.
    key : str, optional
        The dotted key (``"params.platform_mass"``), where known; kept as ``key``.
    """

    def __init__(self, message: str, path: Any = None, key: str | None = None) -> None:
        super().__init__(message)
        self.path = path
        self.key = key


class SimulationError(StewartError, FloatingPointError):
    """A run that stopped: the message names the time, the pose and why.

    Parameters
    ----------
    message : str
        When (step and time), where (the pose) and why the run stopped.
    result : SimulationResult, optional
        The records up to there (None where nothing was recorded); kept as ``result``.
    status : core.codes.Status, optional
        The reason of the stop, where the compiled loop gave one; kept as ``status``.
    step : int, optional
        The step at which it stopped; kept as ``step``.
    """

    def __init__(
        self, message: str, result: Any = None, status: Any = None, step: int | None = None
    ) -> None:
        super().__init__(message)
        self.result = result
        self.status = status
        self.step = step


class StaleGeneratedCode(StewartError, RuntimeError):
    """The generated kernels differ from what the current derive/ sources produce."""


class Terminated(KeyboardInterrupt):
    """A SIGTERM received while an ``io.files.RunFolder`` is open, raised in the main thread.

    The run is abandoned (its files kept in ``partial-<run id>/``) as on Ctrl-C: an interrupt,
    not an error, so a KeyboardInterrupt (``except Exception`` never swallows it), and what
    handles Ctrl-C handles it (the command line: one line, exit 130)."""
