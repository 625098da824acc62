"""The house's rules, checked over the source: the import contracts of pyproject.toml
(import-linter: layers, no cycles, nothing below the app imports files or figures, no sympy in
the runtime), imports inside functions only for optional dependencies (and saying so), every
public module with ``__all__``, and one error family."""

import ast
import importlib
import inspect
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import stewart_sim
from stewart_sim.core import errors

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "stewart_sim"
OPTIONAL = {
    "control",
    "distributed",
    "dask",
    "mujoco",
    "matplotlib",
    "mpl_toolkits",
    "IPython",
    "fcntl",
}
"""The only modules a function may import: optional dependencies (extras) and platform modules."""


def _modules():
    """(dotted name, path) of every runtime module (not derive/, generated/, examples/)."""
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        if not name.endswith("__main__"):
            out.append((name, path))
    return out


def test_import_contracts_hold():
    """lint-imports (import-linter, the contracts in pyproject.toml) passes: a layer imports
    only the layers below it, no module imports its siblings in a circle (imports inside
    functions counted), nothing below the app imports app, io, viz or matplotlib, the runtime
    never imports sympy."""
    code = (
        "import sys; from importlinter.cli import lint_imports_command; "
        "sys.exit(lint_imports_command())"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, "--no-cache"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    assert "0 broken" in done.stdout


def test_imports_inside_functions_are_optional_dependencies_that_say_so():
    """An import inside a function is only of an optional dependency (OPTIONAL), and its line
    says so with a comment ("optional")."""
    found = []
    for _name, path in _modules():
        lines = path.read_text(encoding="utf-8").split("\n")
        for node in ast.walk(ast.parse("\n".join(lines))):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for sub in ast.walk(node):
                if isinstance(sub, ast.Import):
                    roots = {alias.name.split(".")[0] for alias in sub.names}
                elif isinstance(sub, ast.ImportFrom):
                    roots = {(sub.module or "").split(".")[0]} if not sub.level else {"(relative)"}
                else:
                    continue
                line = lines[sub.lineno - 1]
                if not roots <= OPTIONAL or "optional" not in line:
                    found.append(f"{path.relative_to(ROOT)}:{sub.lineno}: {line.strip()}")
    assert not found, (
        "imports inside functions that are not optional dependencies saying so:\n"
        + "\n".join(found)
    )


def test_every_public_module_has_all():
    """Every module of the runtime declares its public names in ``__all__`` (a package's
    ``__init__`` too, where it hands names on), and every name listed exists."""
    missing, wrong = [], []
    for name, path in _modules():
        if name.endswith("__main__") or name == "stewart_sim":
            continue  # the top level's lazy names: checked below
        module = importlib.import_module(name)
        exported = getattr(module, "__all__", None)
        hands_on = path.name == "__init__.py" and any(
            not k.startswith("_") and not inspect.ismodule(v) for k, v in vars(module).items()
        )
        if exported is None and (path.name != "__init__.py" or hands_on):
            missing.append(name)
        wrong += [f"{name}.{item}" for item in exported or () if not hasattr(module, item)]
    assert not missing, f"modules without __all__: {missing}"
    assert not wrong, f"__all__ lists names that do not exist: {wrong}"


def test_the_top_level_surface_resolves():
    """``import stewart_sim`` gives the coherent set: every name of its __all__ resolves (the
    model, the machine, the controllers, the trajectories, the batch runs, the analyses' entry
    points, the errors, the layers)."""
    for name in stewart_sim.__all__:
        assert getattr(stewart_sim, name) is not None, name
    for name in (
        "Model",
        "Params",
        "Machine",
        "SimulationResult",
        "Start",
        "RunOptions",
        "simulate_many",
        "track_many",
        "LegLoop",
        "ComputedTorque",
        "UserController",
        "SumOfSines",
        "linearize_machine",
        "constant_orientation",
        "sizing_report",
        "identify",
        "StewartError",
        "SimulationError",
    ):
        assert name in stewart_sim.__all__, name


def test_the_machine_packages_names_are_imported_on_first_use():
    """``stewart_sim.machine`` hands on its names lazily (core.lazy): each resolves to the object
    of its module, ``dir`` lists them, and any other name is an AttributeError naming the
    package."""
    import stewart_sim.machine as machine
    from stewart_sim.machine import batch, result

    assert machine.SimulationResult is result.SimulationResult is stewart_sim.SimulationResult
    assert machine.track_many is batch.track_many
    assert dir(machine) == sorted(machine.__all__)
    with pytest.raises(AttributeError, match="'stewart_sim.machine' has no attribute 'nothing'"):
        machine.nothing  # noqa: B018


def test_one_error_family():
    """Every error class the runtime defines derives from StewartError and keeps its standard
    base; ArgumentError carries the argument."""
    for cls, standard in (
        (errors.ArgumentError, ValueError),
        (errors.ConfigError, ValueError),
        (errors.SimulationError, FloatingPointError),
        (errors.NonFiniteError, FloatingPointError),
        (errors.StaleGeneratedCode, RuntimeError),
    ):
        assert issubclass(cls, errors.StewartError) and issubclass(cls, standard), cls
    assert errors.ArgumentError("Params.platform_mass", "m").field == "platform_mass"
    defined = []
    for name, _ in _modules():
        module = importlib.import_module(name)
        for _, obj in inspect.getmembers(module, inspect.isclass):
            if (
                issubclass(obj, BaseException)
                and obj.__module__ == module.__name__
                and not obj.__name__.startswith("_")
            ):
                defined.append(obj)
    # Terminated (a SIGTERM in a run folder) is an interrupt, not an error: a KeyboardInterrupt,
    # so that ``except Exception`` never swallows it
    assert issubclass(errors.Terminated, KeyboardInterrupt)
    outside = [
        c.__qualname__
        for c in defined
        if not issubclass(c, errors.StewartError) and c is not errors.Terminated
    ]
    assert not outside, f"public exception classes outside the StewartError family: {outside}"


@pytest.mark.parametrize(
    "module",
    [
        m.name
        for m in pkgutil.iter_modules(stewart_sim.__path__)
        if m.ispkg and m.name not in ("derive", "generated", "examples")
    ],
)
def test_each_layer_is_a_folder_with_a_docstring(module):
    """Each layer is a subpackage whose __init__ says what it holds."""
    package = importlib.import_module(f"stewart_sim.{module}")
    assert (PACKAGE / module / "__init__.py").is_file()
    assert package.__doc__ and len(package.__doc__.split()) >= 5
