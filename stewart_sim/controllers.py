"""The controllers that set the motor voltages at each step, by name (derivation §9).

A controller is a numba function ``controller(t, row, l, ld, y, gains, voltage)``: time (s),
the input row of this step (voltages, or reference leg lengths in m), the leg lengths l and
rates ld that the motor encoders measure (the integral of J Xd from the initial lengths), the
machine state y, its gains array, and the six voltages to write.  The built-in ones are listed
in ``CONTROLLERS``; compiled code selects them by their index there (``machine_core``).
A user's own numba function of the same signature, wrapped in a ``UserController`` that says
how many gains it reads (checked against the gains it is given, so that compiled code never
reads past them), goes through an uncached loop.
Adding a built-in controller means its compiled function in ``machine_core``, its branch in
``machine_core.controller_voltage``, an entry here, and tests.
"""
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LegLoop:
    """Gains of the default per-leg position loop (derivation §9; our choice, the paper gives none).

    V_i = clip(kp (l_ref_i - l_i) - kd ldot_i, +-voltage_limit), on the lengths the motor
    encoders measure.  With the paper's motor a volt drives a free leg at 2.7 mm/s, so
    kp = 40 V/mm closes the loop near 110 rad/s, seven times the experiments' highest
    frequency (5 pi rad/s); the 12 ms mechanical pole damps it, so no kd is needed.  The
    experiments' fastest legs need about 48 V (Exp. 2) and 60 V (Exp. 3): with a 60 V limit the
    loop saturates only while it catches the jump of the reference at t = 0 (Exp. 2 and 3,
    under 0.1 s) and, in Exp. 3 after that, legs 1 and 2 for 7.6 % and 5.7 % of the time (the
    others never; measured at 10 us, reported per run in ``SimulationResult.events``).
    """
    kp: float = 40000.0           # V/m
    kd: float = 0.0               # V s/m
    voltage_limit: float = 60.0   # V

    def __post_init__(self):
        from .checks import real_number
        for name in ("kp", "kd", "voltage_limit"):
            value = getattr(self, name)
            if not (np.isfinite(real_number(f"LegLoop.{name}", value)) and value >= 0):
                raise ValueError(f"LegLoop.{name} must be a finite non-negative number, got {value!r}")
        if self.voltage_limit == 0:
            raise ValueError("LegLoop.voltage_limit must be positive")

    def vector(self) -> np.ndarray:
        """The gains as the compiled loop reads them: kp, kd, voltage_limit."""
        return np.array([self.kp, self.kd, self.voltage_limit], dtype=float)

    def record(self) -> dict:
        """The gains with their units, for params.json."""
        return {"kp_V_per_m": self.kp, "kd_V_s_per_m": self.kd, "voltage_limit_V": self.voltage_limit}


@dataclass(frozen=True)
class Controller:
    """A built-in controller: what its input rows are, and the type of its gains (or None)."""
    name: str
    doc: str
    input: str
    gains: type | None


CONTROLLERS = {
    "open-loop": Controller("open-loop", "the input row is the six motor voltages", "voltages (V)", None),
    "leg-loop": Controller("leg-loop", "per-leg position loop on the encoder lengths (LegLoop)",
                           "reference leg lengths (m)", LegLoop),
}
"""The built-in controllers by name; compiled code takes the index of the name here."""


@dataclass(frozen=True)
class UserController:
    """A user's numba-compiled controller(t, row, l, ld, y, gains, voltage) and the number of
    gains it reads (gains[0] .. gains[n_gains - 1]).  It may read the six entries of row, l, ld
    and voltage and the STATE_SIZE (30) entries of y (machine_core), nothing else."""
    function: object
    n_gains: int
    name: str = "user"

    def __post_init__(self):
        if not hasattr(self.function, "py_func"):
            raise ValueError("UserController.function must be a numba.njit function")
        if isinstance(self.n_gains, bool) or not isinstance(self.n_gains, int) or self.n_gains < 0:
            raise ValueError(f"UserController.n_gains must be a whole number >= 0, got {self.n_gains!r}")

    def check_gains(self, gains) -> np.ndarray:
        """The gains as a float array of exactly n_gains finite numbers."""
        from .checks import real_array
        gains = real_array("gains", [] if gains is None else gains)
        if gains.shape != (self.n_gains,):
            raise ValueError(f"gains must have shape ({self.n_gains},) for {self.name}, got {gains.shape}")
        if not np.all(np.isfinite(gains)):
            raise ValueError(f"gains must be finite, got {gains}")
        return gains


def controller_index(name):
    if name not in CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; allowed: {', '.join(CONTROLLERS)}")
    return tuple(CONTROLLERS).index(name)


OPEN_LOOP, LEG_LOOP = controller_index("open-loop"), controller_index("leg-loop")
