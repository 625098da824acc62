"""Progress bars of long runs: tqdm's auto mode (a widget in a notebook, a bar on a terminal),
or a line per update where the output is neither (a log file, a pipe)."""

from __future__ import annotations

import sys
import time
import warnings
from typing import Any, Protocol

from tqdm import TqdmWarning

with warnings.catch_warnings():
    warnings.simplefilter("ignore", TqdmWarning)  # no ipywidgets: tqdm.auto falls back to text
    from tqdm.auto import tqdm

__all__ = ["Progress", "progress_bar", "interactive"]


class Progress(Protocol):
    """What ``progress_bar`` returns: a tqdm bar, or a line per update (``update``, ``close``)."""

    def update(self, n: int) -> Any:
        """Count ``n`` more units done."""
        ...

    def close(self) -> Any:
        """End the bar."""
        ...


def _isatty(stream: Any) -> bool:
    """Whether the stream is a terminal (False if it cannot tell)."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):  # no isatty, or a closed stream
        return False


def _in_notebook() -> bool:
    """Whether this runs in a Jupyter kernel (where stderr is no terminal but shows a bar)."""
    ipython = sys.modules.get("IPython")
    try:
        return ipython is not None and "IPKernelApp" in ipython.get_ipython().config
    except Exception:  # no running IPython (get_ipython() is None)
        return False


def interactive() -> bool:
    """Whether a bar can be shown: a notebook, or stderr a terminal.

    Returns
    -------
    bool
    """
    return _in_notebook() or _isatty(sys.stderr)


def progress_bar(
    total: int,
    progress: bool | str | None,
    label: str | None = None,
    unit: str = "step",
    show_by_default: bool = False,
) -> Progress | None:
    """A progress bar over ``total`` units.

    When stderr is neither a terminal nor a notebook, a requested bar is a line per update.

    Parameters
    ----------
    total : int
        The units to do.
    progress : bool, str or None
        None shows one if ``show_by_default`` and the output is interactive; True always shows
        one; a string always shows one, labelled with it (else ``label`` labels it); False
        none.
    label : str, optional
        The bar's label.
    unit : str, optional
        The unit counted (default ``"step"``).
    show_by_default : bool, optional
        Whether ``progress=None`` shows a bar (on interactive output).

    Returns
    -------
    Progress or None
        The bar (tqdm's, or lines on stderr), or None if none is shown.
    """
    if isinstance(progress, str):
        label, progress = progress, True
    shown = interactive()
    if progress is None:
        progress = shown and show_by_default
    if not progress:
        return None
    if not shown:
        return _ProgressLines(total, label, unit)
    return tqdm(total=total, unit=unit, unit_scale=True, leave=False, desc=label)


class _ProgressLines:
    """A progress "bar" for output that is not a terminal: one line per update on stderr."""

    def __init__(self, total: int, label: str | None, unit: str) -> None:
        self.total, self.done, self.label, self.unit = total, 0, label or "simulation", unit
        self.start = time.perf_counter()

    def update(self, n: int) -> None:
        """Count ``n`` more units and print a line (nothing for n <= 0)."""
        if n <= 0:
            return
        self.done += n
        print(
            f"{self.label}: {self.done}/{self.total} {self.unit}s "
            f"({100 * self.done / self.total:.0f} %), "
            f"{time.perf_counter() - self.start:.1f} s",
            file=sys.stderr,
            flush=True,
        )

    def close(self) -> None:
        """Nothing to close."""
        pass
