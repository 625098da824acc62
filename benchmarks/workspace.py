"""Workspace and conditioning-map figures (stewart_sim.analysis.workspace), printed: best of
repeats."""

import dataclasses
import math

from benchmarks.timing import best_with_result
from stewart_sim import Model
from stewart_sim.analysis import workspace
from stewart_sim.presets import paper


def run():
    print(
        "\n== workspace (stewart_sim.analysis.workspace), the paper's platform, "
        "model A/exact/lumped"
    )
    model = Model("A", "exact", "lumped", params=paper.params())
    limited = Model(params=dataclasses.replace(model.params, joint_angle_limit=math.radians(30.0)))
    workspace.constant_orientation(model, resolution=10)  # load the compiled kernels
    for name, m in (("no joint limit", model), ("joints within 30 deg", limited)):
        t, r = best_with_result(lambda m=m: workspace.constant_orientation(m))
        print(
            f"constant orientation 0, {name}, resolution {r.resolution}: "
            f"{r.volume * 1e6:.4f} cm^3 +- {r.volume_error * 1e6:.2g} cm^3 in {t:.2f} s "
            f"({r.columns_per_second:,.0f} columns/s)"
        )
    t, r = best_with_result(lambda: workspace.orientation(model))
    print(
        f"orientation at home, resolution {r.resolution}: {r.volume:.5f} +- "
        f"{r.volume_error:.2g} rad^3 in {t:.2f} s ({r.poses_per_second:,.0f} poses/s)"
    )
    t, r = best_with_result(lambda: workspace.conditioning_map(model))
    print(
        f"conditioning map xy {r.resolution}x{r.resolution}: {t:.2f} s "
        f"({r.poses_per_second:,.0f} poses/s)"
    )


if __name__ == "__main__":
    run()
