"""Designs per second per core: in-process, through `cdpr-boundary batch --jobs 2`, and through
Dask at chunks of 1, 10 and 50, on kntu8 slices (z = -0.05) and kntu8 volumes.

    python examples/python/throughput.py [--designs N] [--volumes N] [--binary PATH]

Each figure is the median of 3 runs (this machine is noisy); per core divides by the processes
used (1 in-process, 2 for batch --jobs 2 and for the two Dask workers).
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

import numpy as np

import cdpr_boundary as c


def designs(k, seed=3):
    d = c.Robot.builtin("kntu8").to_dict()
    rng = np.random.default_rng(seed)
    return [dict(d, name=f"design-{i}", cables=[
        dict(cable, base=(np.array(cable["base"]) + rng.uniform(-0.05, 0.05, 3)).tolist())
        for cable in d["cables"]]) for i in range(k)]


def median_rate(n, run, repeats=3):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        run()
        times.append(time.perf_counter() - t)
    return n / statistics.median(times)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=400, help="slices per measurement")
    ap.add_argument("--volumes", type=int, default=8, help="volumes per measurement")
    ap.add_argument("--binary", default="target/release/cdpr-boundary")
    args = ap.parse_args(argv)
    from dask.distributed import Client, LocalCluster

    rows = []
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        client.run(lambda: c.Robot.builtin("kntu8").slice(z=-0.05).area)  # warm the workers
        for what, n, request in [("slice", args.designs, {"slice": {"z": -0.05}}),
                                 ("volume", args.volumes, {"mesh": {}})]:
            if n == 0:
                continue
            ds = designs(n)
            lines = "".join(json.dumps({"id": i, "robot": d, **request}) + "\n" for i, d in enumerate(ds))
            serial = median_rate(n, lambda: c.run_requests(ds, request))
            rows.append((what, "in-process, 1 thread", serial, 1))
            if os.path.exists(args.binary):
                rate = median_rate(n, lambda: subprocess.run(
                    [args.binary, "batch", "--jobs", "2", "-q"], input=lines, text=True,
                    capture_output=True, check=False))
                rows.append((what, "batch --jobs 2", rate, 2))
            for chunk in (1, 10, 50):
                if chunk > n and chunk != 1:
                    continue
                rate = median_rate(n, lambda: c.sweep(ds, request, client=client, chunk=chunk))
                rows.append((what, f"Dask, 2 workers, chunk {chunk}", rate, 2))
    print("| job | path | designs/s | designs/s per core | per core vs in-process |")
    print("| --- | --- | --- | --- | --- |")
    base = {}
    for what, path, rate, cores in rows:
        base.setdefault(what, rate)
        print(f"| {what} | {path} | {rate:.3g} | {rate / cores:.3g} | {rate / cores / base[what]:.0%} |")


if __name__ == "__main__":
    sys.exit(main())
