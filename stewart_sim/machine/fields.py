"""The fields of a run's records, as columns with their units: one source of truth for the
names that files, tables, linearizations and figures use (SI unless a column says mm)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "SeriesField",
    "SERIES_FIELDS",
    "REFERENCE",
    "TIME_COLUMN",
    "LEG_NUMBERS",
    "per_leg",
    "POSE_NAMES",
    "RATE_NAMES",
    "CURRENT_NAMES",
    "VOLTAGE_NAMES",
    "LENGTH_NAMES",
    "FORCE_NAMES",
]

LEG_NUMBERS = range(1, 7)


@dataclass(frozen=True)
class SeriesField:
    """How one (n, 6) field appears as columns: a column name per component (its unit the
    suffix), and the scale from SI to the column's unit."""

    columns: tuple[str, ...]
    scale: float = 1.0


def per_leg(pattern: str) -> tuple[str, ...]:
    """The six names of ``pattern`` with {i} the leg number 1-6."""
    return tuple(pattern.format(i=i) for i in LEG_NUMBERS)


SERIES_FIELDS = {
    "leg_lengths": SeriesField(per_leg("l{i}_mm"), 1e3),
    "leg_lengths_integrated": SeriesField(per_leg("l{i}_integrated_mm"), 1e3),
    "x": SeriesField(("x_m", "y_m", "z_m", "alpha_rad", "beta_rad", "gamma_rad")),
    "xd": SeriesField(
        ("vx_m_s", "vy_m_s", "vz_m_s", "alpha_rate_rad_s", "beta_rate_rad_s", "gamma_rate_rad_s")
    ),
    "voltage": SeriesField(per_leg("voltage{i}_V")),
    "current": SeriesField(per_leg("current{i}_A")),
}
"""The fields of each simulation (SimulationResult), in the order of a run's CSV columns."""
REFERENCE = SeriesField(per_leg("reference_l{i}_mm"), 1e3)
TIME_COLUMN = "t_s"

POSE_NAMES = SERIES_FIELDS["x"].columns
RATE_NAMES = SERIES_FIELDS["xd"].columns
CURRENT_NAMES = SERIES_FIELDS["current"].columns
VOLTAGE_NAMES = SERIES_FIELDS["voltage"].columns
LENGTH_NAMES = per_leg("l{i}_m")
FORCE_NAMES = per_leg("force{i}_N")
"""Names of states, inputs and outputs with their units (as the columns of a run's CSV)."""
