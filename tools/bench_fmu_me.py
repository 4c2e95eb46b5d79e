"""Time the plant FMU over 10 s through fmpy, as model exchange (CVode) beside
co-simulation (its own RK4), with the same piecewise-constant torques.

    python tools/bench_fmu_me.py [--fmu target/test-fmu/ScaraPlant.fmu] [--repeat 5]

(package the FMUs first: ``scara fmu --out target/test-fmu``). Each configuration runs
``--repeat`` times, interleaved so that machine load hits all alike; the median wall time
is printed, with the ratio to the co-simulation run and the largest difference of the
angles from a co-simulation run at internal_step 1e-5 s.
"""

import argparse
import statistics
import time

import numpy as np
from fmpy import simulate_fmu

OUT = ["q1", "q2", "dq1", "dq2"]


def torques(stop):
    """Torques switching every 0.25 s (input events for model exchange)."""
    rng = np.random.default_rng(3)
    edges = np.arange(0.0, stop + 1e-12, 0.25)
    levels = np.column_stack([rng.uniform(-1.5, 1.5, len(edges)), rng.uniform(-0.6, 0.6, len(edges))])
    rows = [(0.0, *levels[0])]
    for k in range(1, len(edges)):
        rows += [(edges[k], *levels[k - 1]), (edges[k], *levels[k])]
    return np.array(rows, dtype=[("time", float), ("tau1", float), ("tau2", float)])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fmu", default="target/test-fmu/ScaraPlant.fmu")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--stop", type=float, default=10.0)
    args = ap.parse_args()
    u = torques(args.stop)
    common = dict(stop_time=args.stop, input=u, output_interval=1e-3, output=OUT)
    runs = {
        "co-simulation (RK4 1e-4 s, 1 ms steps)": dict(fmi_type="CoSimulation"),
        "model exchange, CVode rtol 1e-6": dict(fmi_type="ModelExchange", solver="CVode",
                                                relative_tolerance=1e-6),
        "model exchange, CVode rtol 1e-8": dict(fmi_type="ModelExchange", solver="CVode",
                                                relative_tolerance=1e-8),
    }
    reference = simulate_fmu(args.fmu, fmi_type="CoSimulation",
                             start_values={"internal_step": 1e-5}, **common)
    times = {k: [] for k in runs}
    results = {}
    for _ in range(args.repeat):
        for name, kw in runs.items():
            t = time.perf_counter()
            results[name] = simulate_fmu(args.fmu, **kw, **common)
            times[name].append(time.perf_counter() - t)
    base = statistics.median(times[next(iter(runs))])
    print(f"{args.stop:g} s of the plant through fmpy, median of {args.repeat}:")
    for name in runs:
        r = results[name]
        _, first = np.unique(r["time"], return_index=True)
        r = r[first]
        err = max(np.max(np.abs(np.interp(reference["time"], r["time"], r[n]) - reference[n]))
                  for n in ("q1", "q2"))
        m = statistics.median(times[name])
        print(f"  {name}: {m:.3f} s ({m / base:.2f}x co-simulation), "
              f"largest angle difference {err:.1e} rad")


if __name__ == "__main__":
    main()
