"""examples/quickstart.ipynb runs from top to bottom in a Jupyter kernel (python3 of this
environment), without an error, and its cells print what they promise."""

import re
import time
from pathlib import Path

import pytest

from support import message_lines

nbclient = pytest.importorskip(
    "nbclient",
    reason="nbclient is not installed (pip install nbclient nbformat "
    "ipykernel) to execute the example notebook",
)
nbformat = pytest.importorskip(
    "nbformat", reason="nbformat is not installed (pip install nbformat)"
)

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "quickstart.ipynb"


def _text(cell):
    """The text a code cell printed (stdout and stderr streams, and plain-text results)."""
    parts = []
    for output in cell.get("outputs", []):
        if output["output_type"] == "stream":
            parts.append(output["text"])
        elif output["output_type"] in ("execute_result", "display_data"):
            parts.append(output.get("data", {}).get("text/plain", ""))
    return "".join(parts)


def test_shipped_notebook_has_no_outputs():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nbformat.validate(nb)
    code = [cell for cell in nb.cells if cell.cell_type == "code"]
    assert code and all(not cell.outputs and cell.execution_count is None for cell in code)


def test_quickstart_notebook_runs(tmp_path):
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        nb, kernel_name="python3", timeout=600, resources={"metadata": {"path": str(tmp_path)}}
    )
    start = time.perf_counter()
    client.execute()  # raises CellExecutionError, with the cell and its traceback, on an error
    seconds = time.perf_counter() - start
    print(f"quickstart.ipynb executed in {seconds:.1f} s")
    code = [cell for cell in nb.cells if cell.cell_type == "code"]
    assert not [o for cell in code for o in cell.outputs if o["output_type"] == "error"]
    texts = [_text(cell) for cell in code]
    everything = "\n".join(texts)
    assert (
        "Machine(Model(jacobian='A', angular_velocity='exact', legs='lumped'), electrical='static')"
        in everything
    )
    # the simulation: its tracking error is a number of micrometres, well under a millimetre
    error = re.search(r"largest leg-length tracking error: ([0-9.eE+-]+) um", everything)
    assert error and 0 <= float(error.group(1)) < 1000
    # the modes: 12 states of the static machine, each mode with its frequency in Hz
    modes = next(t for t in texts if "modes of A" in t)
    assert "12 modes of A (12 states)" in modes
    frequencies = [float(f) for f in re.findall(r"([0-9.eE+-]+) Hz", modes)]
    assert len(frequencies) == 12 and all(f >= 0 for f in frequencies)
    assert any(1 < f < 100 for f in frequencies)  # the legs' mechanical modes, about 10 Hz
    # the figures were drawn (PNG outputs: the tracking figure, and viz.figures.bode_figure of the
    # frequency response, which needs python-control, the "control" extra)
    images = [o for cell in code for o in cell.outputs if "image/png" in o.get("data", {})]
    assert len(images) >= 2


def test_progress_without_a_terminal_is_a_line_per_chunk(monkeypatch, capsys):
    """Progress requested where stderr is no terminal (here pytest's capture): a labelled line per
    chunk; a string as ``RunOptions.progress`` is the label, True labels with the machine and
    controller; None shows nothing there."""
    import numpy as np

    import stewart_sim.machine.machine as machine_module
    from stewart_sim import Machine, Model, RunOptions
    from stewart_sim.presets import paper

    monkeypatch.setattr(machine_module, "CHUNK_STEPS", 40)
    mach = Machine(Model(params=paper.params()), electrical="static")
    volts = np.zeros((100, 6))
    mach.simulate(volts, 5e-4, options=RunOptions(progress="my run"))
    lines = message_lines(capsys.readouterr().err)
    assert len(lines) == 3 and all(
        line.startswith("my run: ") and "/100 steps" in line for line in lines
    )
    assert "(100 %)" in lines[-1]
    mach.simulate(volts, 5e-4, options=RunOptions(progress=True))
    lines = message_lines(capsys.readouterr().err)
    assert len(lines) == 3 and lines[0].startswith(f"{mach!r}, open-loop: ")
    mach.simulate(volts, 5e-4)
    assert message_lines(capsys.readouterr().err) == []
