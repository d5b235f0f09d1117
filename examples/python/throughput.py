"""Designs per second per core: in-process, through `cdpr-boundary batch --jobs 2`, and through
Dask at chunks of 1, 10 and 50, on kntu8 slices (z = -0.05) and kntu8 volumes; beside them, two
independent one-thread `batch` processes side by side, the most two cores give at that moment.

    python examples/python/throughput.py [--designs N] [--volumes N] [--binary PATH]

Each figure is the median of 3 rounds, each round running every path once in turn (this machine is
noisy, and drift then falls on all paths alike); per core divides by the processes used (1
in-process, 2 for batch --jobs 2 and for the two Dask workers).
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import cdpr_boundary as c


def designs(k, seed=3):
    d = c.Robot.builtin("kntu8").to_dict()
    rng = np.random.default_rng(seed)
    return [dict(d, name=f"design-{i}", cables=[
        dict(cable, base=(np.array(cable["base"]) + rng.uniform(-0.05, 0.05, 3)).tolist())
        for cable in d["cables"]]) for i in range(k)]


def median_rates(jobs, repeats=3):
    """Designs a second of each (n, run) in `jobs`, the median of `repeats` rounds; each round
    runs every job once, in turn, so that the machine's drift (this one varies by 10 % from one
    minute to the next) falls on all of them alike."""
    times = [[] for _ in jobs]
    for _ in range(repeats):
        for k, (_, run) in enumerate(jobs):
            t = time.perf_counter()
            run()
            times[k].append(time.perf_counter() - t)
    return [n / statistics.median(ts) for (n, _), ts in zip(jobs, times)]


def two_processes(binary, files):
    """Runs one `batch` process per input file at once (files, not pipes: a pipe's buffer would
    hold the second back until the first had read its input), and waits for both."""
    procs = [subprocess.Popen([binary, "batch", "-q", f], stdout=subprocess.DEVNULL)
             for f in files]
    for p in procs:
        p.wait()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--designs", type=int, default=400, help="slices per measurement")
    ap.add_argument("--volumes", type=int, default=8, help="volumes per measurement")
    ap.add_argument("--binary", default="target/release/cdpr-boundary")
    args = ap.parse_args(argv)
    from dask.distributed import Client, LocalCluster

    rows = []
    tmp = tempfile.mkdtemp(prefix="cdpr-throughput-")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        client.run(lambda: c.Robot.builtin("kntu8").slice(z=-0.05).area)  # warm the workers
        for what, n, request in [("slice", args.designs, {"slice": {"z": -0.05}}),
                                 ("volume", args.volumes, {"mesh": {}})]:
            if n == 0:
                continue
            ds = designs(n)
            lines = "".join(json.dumps({"id": i, "robot": d, **request}) + "\n" for i, d in enumerate(ds))
            paths = [("in-process, 1 thread", 1, lambda: c.run_requests(ds, request))]
            if os.path.exists(args.binary):
                paths.append(("batch --jobs 2", 2, lambda: subprocess.run(
                    [args.binary, "batch", "--jobs", "2", "-q"], input=lines, text=True,
                    capture_output=True, check=False)))
                # The machine's own ceiling: two independent one-thread processes side by side,
                # each on half the lines (nothing shared; what two cores give at that moment).
                halves = []
                for k, part in enumerate((ds[:n // 2], ds[n // 2:])):
                    f = os.path.join(tmp, f"{what}-{k}.jsonl")
                    with open(f, "w") as out:
                        out.writelines(json.dumps({"id": i, "robot": d, **request}) + "\n"
                                       for i, d in enumerate(part))
                    halves.append(f)
                paths.append(("2 batch processes side by side (ceiling)", 2,
                              lambda: two_processes(args.binary, halves)))
            for chunk in (1, 10, 50):
                if chunk > n and chunk != 1:
                    continue
                paths.append((f"Dask, 2 workers, chunk {chunk}", 2,
                              lambda chunk=chunk: c.sweep(ds, request, client=client, chunk=chunk)))
            rates = median_rates([(n, run) for _, _, run in paths])
            rows.extend((what, path, rate, cores) for (path, cores, _), rate in zip(paths, rates))
    shutil.rmtree(tmp, ignore_errors=True)
    print("| job | path | designs/s | designs/s per core | per core vs in-process |")
    print("| --- | --- | --- | --- | --- |")
    base = {}
    for what, path, rate, cores in rows:
        base.setdefault(what, rate)
        print(f"| {what} | {path} | {rate:.3g} | {rate / cores:.3g} | {rate / cores / base[what]:.0%} |")


if __name__ == "__main__":
    sys.exit(main())
