"""What the controllers read of the encoders: their resolution, noise and delay (``Sensing``).

At each controller sample the encoders read each leg's length (the screw's travel, the state's
integrated lengths) and rate. The ideal sensor (the default) gives them exactly. Otherwise each
length is quantized to ``resolution`` after a Gaussian ``noise`` (a seeded generator of its
own, so that a run gives the same readings on any machine and in any thread); with either, the
rate is what an encoder interface gets, the difference of two successive readings over the
sample period (the exact rate at the first sample); and a ``delay`` of k samples hands the
controller the readings of k samples before (the first reading until then).

The readings live in the controller memory, ``memory[SENSOR_MEMORY]`` (``laws`` places it
before the user's part), so that they persist over a run's chunks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ..core.checks import count, real_number
from ..core.compiled import chosen_when_compiled, is_none, njit
from ..core.errors import ArgumentError

__all__ = [
    "MAX_DELAY",
    "Sensing",
    "SensorModel",
    "SENSOR_SLOTS",
    "modelled_readings",
    "exact_readings",
    "read_encoders",
]

MAX_DELAY = 16
"""The largest delay, in controller samples."""
_STATE, _COUNT = 0, 1  # then the last reading (6), from slot 2
_RING = 8  # then (MAX_DELAY + 1) readings of the lengths and the rates, 12 slots each
SENSOR_SLOTS = _RING + 12 * (MAX_DELAY + 1)
"""The controller-memory slots a sensor model keeps."""
_MODULUS = float(2**48)


class SensorModel(NamedTuple):
    """The sensor's constants as compiled code takes them (``Sensing.compiled``).

    Parameters
    ----------
    resolution : float
        m (0: none).
    noise : float
        The reading's standard deviation, m (0: none).
    delay : int
        Samples.
    seed : float
        The generator's seed, an integer below 2^48.
    """

    resolution: float
    noise: float
    delay: int
    seed: float


@dataclass(frozen=True)
class Sensing:
    """The encoders' resolution, noise and delay (see the module).

    Parameters
    ----------
    resolution : float, optional
        m per count (default 0: exact).
    noise : float, optional
        The standard deviation of a reading, m (default 0).
    delay : int, optional
        Controller samples between a reading and its use, 0 to ``MAX_DELAY`` (default 0).
    seed : int, optional
        The noise's seed, 0 to 2^48 - 1 (default 0).

    Raises
    ------
    ArgumentError
        Naming the field (``"Sensing.resolution"``, ...) for a value that is negative, not
        finite or out of range.
    """

    resolution: float = 0.0
    noise: float = 0.0
    delay: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("resolution", "noise"):
            value = real_number(f"Sensing.{name}", getattr(self, name))
            if not (math.isfinite(value) and 0.0 <= value < 1.0):
                raise ArgumentError(
                    f"Sensing.{name}",
                    f"Sensing.{name} must be a finite number of m in [0, 1), got {value!r}",
                )
            object.__setattr__(self, name, float(value))
        delay = count(self.delay, "Sensing.delay", minimum=0)
        if delay > MAX_DELAY:
            raise ArgumentError(
                "Sensing.delay", f"Sensing.delay must be at most {MAX_DELAY} samples, got {delay}"
            )
        object.__setattr__(self, "delay", delay)
        seed = count(self.seed, "Sensing.seed", minimum=0)
        if seed >= 2**48:
            raise ArgumentError("Sensing.seed", f"Sensing.seed must be below 2^48, got {seed}")
        object.__setattr__(self, "seed", seed)

    @property
    def ideal(self) -> bool:
        """Whether the readings are exact and current (no resolution, noise nor delay)."""
        return self.resolution == 0.0 and self.noise == 0.0 and self.delay == 0

    def compiled(self) -> SensorModel | None:
        """The constants as compiled code takes them; None for the ideal sensor, whose runs
        compile no sensor model (``read_encoders``)."""
        if self.ideal:
            return None
        return SensorModel(self.resolution, self.noise, self.delay, float(self.seed))


@njit(allocates=False)
def _uniform(memory):
    """The next of drand48's numbers in (0, 1): x <- (0x5DEECE66D x + 11) mod 2^48, its
    state in ``memory[_STATE]`` (exact in a float)."""
    x = np.uint64(memory[_STATE])
    x = (np.uint64(0x5DEECE66D) * x + np.uint64(11)) & np.uint64(0xFFFFFFFFFFFF)
    memory[_STATE] = float(x)
    return (float(x) + 0.5) / _MODULUS


@njit(allocates=False)
def _normal(memory):
    """A standard normal number (Box-Muller on two uniforms)."""
    u, v = _uniform(memory), _uniform(memory)
    return math.sqrt(-2.0 * math.log(u)) * math.cos(2.0 * math.pi * v)


@njit(allocates=False)
def modelled_readings(sensor, period, lengths, rates, memory, out_lengths, out_rates):
    """The readings of a sensor model at a controller sample, into ``out_lengths`` and
    ``out_rates``.

    Parameters
    ----------
    sensor : SensorModel
        The sensor's constants.
    period : float
        The controller's sample period, s.
    lengths, rates : numpy.ndarray, shape (6,)
        The true encoder lengths (m) and rates (m/s).
    memory : numpy.ndarray
        The sensor's slots (``SENSOR_SLOTS``, zero at the run's start); updated.
    out_lengths, out_rates : numpy.ndarray, shape (6,)
        Written: what the controller reads.
    """
    n = int(memory[_COUNT])
    if n == 0:
        memory[_STATE] = sensor.seed
    read = out_lengths  # this sample's reading, before the delay
    for i in range(6):
        value = lengths[i]
        if sensor.noise > 0.0:
            value += sensor.noise * _normal(memory)
        if sensor.resolution > 0.0:
            value = sensor.resolution * math.floor(value / sensor.resolution + 0.5)
        read[i] = value
    exact = sensor.resolution == 0.0 and sensor.noise == 0.0
    for i in range(6):
        out_rates[i] = rates[i] if exact or n == 0 else (read[i] - memory[2 + i]) / period
        memory[2 + i] = read[i]
    slot = _RING + 12 * (n % (MAX_DELAY + 1))
    for i in range(6):
        memory[slot + i] = read[i]
        memory[slot + 6 + i] = out_rates[i]
    past = _RING + 12 * (max(n - sensor.delay, 0) % (MAX_DELAY + 1))
    for i in range(6):
        out_lengths[i] = memory[past + i]
        out_rates[i] = memory[past + 6 + i]
    memory[_COUNT] = n + 1


@njit(allocates=False)
def exact_readings(sensor, period, lengths, rates, memory, out_lengths, out_rates):
    """The ideal sensor's readings: the true lengths and rates (``sensor`` None; the period and
    memory are not read)."""
    for i in range(6):
        out_lengths[i] = lengths[i]
        out_rates[i] = rates[i]


@chosen_when_compiled(
    lambda sensor, *_: exact_readings if is_none(sensor) else modelled_readings, allocates=False
)
def read_encoders(sensor, period, lengths, rates, memory, out_lengths, out_rates):
    """The encoders' readings at a controller sample, for compiled code: ``exact_readings``
    where ``sensor`` is None (the ideal sensor), ``modelled_readings`` where it is a
    SensorModel, chosen when the caller compiles.

    Parameters
    ----------
    sensor, period, lengths, rates, memory, out_lengths, out_rates
        As ``modelled_readings``' (``sensor`` a SensorModel or None).
    """
