"""Sweep throughput (stewart_sim.app.sweep): runs per second of a 4 x 4 product sweep of the paper's
experiment 2 (2 s, dt 5e-4 s, electrical static), end to end (checking every run's
configuration, running, writing sweep.csv/json/png): on local threads (one, and every core),
and on a local Dask cluster of two single-threaded workers, in-process (processes=False)
and as two worker processes (processes=True, warmed first: they load the compiled kernels
from numba's cache once each).  Every table is checked to be the same as the local one.

    python -m benchmarks.sweep
"""

import tempfile
from pathlib import Path

from benchmarks.timing import best_with_result

TOML = """
[model]
electrical = "static"
[input]
kind = "experiment"
number = 2
[run]
dt = 5e-4
duration = 2.0
[output]
plot = false
[sweep]
"params.platform_mass" = [0.8, 1.1324, 1.5, 2.0]
"controller.kp" = [20000.0, 30000.0, 40000.0, 60000.0]
"""


def run():
    import os

    from stewart_sim.app import sweep

    print(
        "\n== sweep: 4 x 4 product of experiment 2, 2 s at dt 5e-4 s, static (runs per second, "
        "end to end)"
    )
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        path = tmp / "sweep.toml"
        path.write_text(TOML, encoding="utf-8")
        n = len(sweep.plan_sweep(path).values)
        sweep.run_sweep(path, out=tmp / "warm")  # compile / load the kernels

        def timed(label, **kwargs):
            out = tmp / label.replace(" ", "_")
            seconds, outcome = best_with_result(
                lambda: sweep.run_sweep(path, out=out, **kwargs), repeat=2
            )
            text = (out / "sweep.csv").read_text()
            return seconds, outcome, text

        t1, _, reference = timed("local 1", workers=1)
        print(f"local, 1 thread: {n / t1:.2f} runs/s ({t1:.2f} s for {n} runs)")
        tn, outcome, text = timed("local all")
        threads = outcome.settings["workers"]
        print(
            f"local, {threads} threads (cores: {os.cpu_count()}): {n / tn:.2f} runs/s "
            f"({t1 / tn:.2f}x one thread)"
        )
        assert text == reference
        try:
            import distributed
        except ImportError:
            print('Dask: not installed (pip install "stewart-sim[sweep]")')
            return
        for processes in (False, True):
            with (
                distributed.LocalCluster(
                    n_workers=2, threads_per_worker=1, processes=processes, dashboard_address=None
                ) as cluster,
                distributed.Client(cluster) as client,
            ):
                # the workers load the kernels
                sweep.run_sweep(path, out=tmp / "warm-dask", scheduler=client)
                td, outcome, text = timed(f"dask {processes}", scheduler=client)
                assert text == reference
                chunks, tasks = outcome.settings["chunk_size"], outcome.settings["tasks"]
                print(
                    f"Dask LocalCluster, 2 workers x 1 thread, processes={processes}: "
                    f"{n / td:.2f} runs/s (chunks of {chunks}, {tasks} tasks)"
                )


if __name__ == "__main__":
    run()
