"""Live panels (issue 17): how long a slider move takes, warm, on this machine.

Targets: a drift redraw well under 100 ms, a budget re-solve under 1 s. Prints the median of
repeated moves, split into the model's part and the figure's (PNG) part.

    python benchmarks/bench_explore.py
"""

import statistics
import time

from inspro import explore


def median_update(panel, control, values) -> float:
    times = []
    for v in values:
        panel.controls[control].value = v
        times.append(panel.last_update_s)
    return statistics.median(times)


def main() -> None:
    t0 = time.perf_counter()
    drift = explore.drift_panel()
    print(f"drift panel built (first compile): {time.perf_counter() - t0:.2f} s")
    values = [0.01 + 0.001 * k for k in range(20)]
    print(
        f"drift, a source slider (rescale + redraw): median {1e3 * median_update(drift, 'eps_g', values):.0f} ms"
    )
    t0 = time.perf_counter()
    for _ in range(20):
        drift._responses()  # cached: the model's part of a source move
        drift.curves = {s: drift._unit[s][:, 0] * 1.0 for s in explore.DRIFT_SOURCES}
    print(f"  of which the model: {1e3 * (time.perf_counter() - t0) / 20:.2f} ms")
    lats = [40.0 + k for k in range(10)]
    print(
        f"drift, the latitude slider (new exact responses): median {1e3 * median_update(drift, 'latitude', lats):.0f} ms"
    )
    drift.controls["model"].value = "local-level"
    print(
        f"drift 3D, a source slider: median {1e3 * median_update(drift, 'eps_a', [40.0 + k for k in range(20)]):.0f} ms"
    )
    t0 = time.perf_counter()
    b = explore.budget_panel()
    print(f"budget panel built: {time.perf_counter() - t0:.2f} s")
    print(
        f"budget, the bound (a Parameter re-solve + catalog + redraw): median {median_update(b, 'bound', [0.8 + 0.05 * k for k in range(10)]):.2f} s"
    )
    print(
        f"budget, a cost model (a new problem): median {median_update(b, 'cost eps_g', [20000.0 + 2000 * k for k in range(5)]):.2f} s"
    )


if __name__ == "__main__":
    main()
