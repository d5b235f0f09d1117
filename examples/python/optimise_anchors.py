"""Maximise kntu8's workspace over its anchors' heights, with scipy's differential evolution fed by
a Dask cluster.

    python examples/python/optimise_anchors.py [--volume] [--maxiter N] [--out DIR]

Eight variables (each anchor's z, within the frame's [-0.5, 0.5] m), bounded; the objective is the
exact slice area at z = -0.05 (with --volume, the mesh volume: about a second a design, so keep
--maxiter small). Each generation's designs are evaluated at once, in chunks over a local Dask
cluster (one worker process per core), by `cdpr_boundary.slice_areas`. Prints the best design and
its improvement over kntu8, and writes the best design's robot file and figure to DIR (default
out/optimise/). A design whose slice fails counts as no workspace, so one bad design does not stop
the search.
"""

import argparse
import os
import pathlib
import sys
import time

import numpy as np
from scipy.optimize import differential_evolution

import cdpr_boundary as c

PLANE = -0.05
BOUNDS = [-0.5, 0.5, -0.5, 0.5]


def objective_chunk(heights, bases, platforms, volume):
    """Negated areas (or volumes) of a chunk of designs: heights (k, 8)."""
    designs = np.repeat(bases[None, :, :], len(heights), axis=0)
    designs[:, :, 2] = heights
    if volume:
        values, status = c.volumes(designs, platforms)
    else:
        values, status = c.slice_areas(designs, platforms, z=PLANE, bounds=BOUNDS)
    return -np.where(status == 0, values, 0.0)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--volume", action="store_true", help="maximise the mesh volume instead")
    ap.add_argument("--maxiter", type=int, default=15, help="generations (default 15)")
    ap.add_argument("--popsize", type=int, default=6, help="population per variable (default 6)")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="Dask worker processes")
    ap.add_argument("--out", default="out/optimise", help="folder for the best design's files")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)

    from dask.distributed import Client, LocalCluster

    kntu8 = c.Robot.builtin("kntu8")
    d = kntu8.to_dict()
    bases = np.array([cable["base"] for cable in d["cables"]], dtype=float)
    platforms = np.array([cable["platform"] for cable in d["cables"]], dtype=float)
    start = time.perf_counter()
    with LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                      host="127.0.0.1", dashboard_address=None) as cluster, Client(cluster) as client:
        bases_f = client.scatter(bases, broadcast=True)
        platforms_f = client.scatter(platforms, broadcast=True)

        evaluated = [0]

        def objective(x):
            # x: (8, S), a whole generation (vectorized): chunks of it on the workers.
            heights = np.atleast_2d(x.T)
            evaluated[0] += len(heights)
            chunks = np.array_split(heights, max(1, min(len(heights), 2 * args.workers)))
            futures = client.map(objective_chunk, chunks, bases=bases_f, platforms=platforms_f,
                                 volume=args.volume, pure=False)
            return np.concatenate(client.gather(futures))

        base_value = -objective(bases[:, 2][:, None])[0]
        result = differential_evolution(
            objective, bounds=[(-0.5, 0.5)] * 8, maxiter=args.maxiter, popsize=args.popsize,
            seed=args.seed, vectorized=True, updating="deferred", polish=False, tol=0, atol=0,
        )
    elapsed = time.perf_counter() - start
    what, unit = ("volume", "m^3") if args.volume else (f"slice area at z = {PLANE}", "m^2")
    best = -result.fun
    print(f"kntu8 {what}: {base_value:.6f} {unit}")
    print(f"best {what}: {best:.6f} {unit} ({best / base_value:.3f}x kntu8) after "
          f"{result.nit} generations, {evaluated[0]} designs, {elapsed:.1f} s on {args.workers} "
          f"Dask workers")
    print("best anchor heights (m):", np.array2string(result.x, precision=4, separator=", "))

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    best_robot = dict(d, name="kntu8-optimised",
                      description=f"kntu8 with anchor heights maximising the {what} "
                                  f"(examples/python/optimise_anchors.py)")
    best_robot["cables"] = [dict(cable, base=[cable["base"][0], cable["base"][1], float(z)])
                            for cable, z in zip(d["cables"], result.x)]
    robot = c.Robot.from_dict(best_robot)
    toml_path = out / "kntu8-optimised.toml"
    toml_path.write_text(robot.to_toml())
    s = robot.slice(z=PLANE, bounds=BOUNDS)
    svg_path = out / f"kntu8-optimised-z{PLANE}.svg"
    svg_path.write_text(s.svg())
    print(f"wrote {toml_path} and {svg_path}")
    print(f"check: cdpr-boundary slice --robot {toml_path} --z {PLANE} --bounds "
          f"{','.join(str(b) for b in BOUNDS)}")
    return best, base_value


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
