"""Sweeps on a Dask LocalCluster (two worker processes on 127.0.0.1): the same answers as the
serial run, bit for bit, in input order."""

import numpy as np
import pytest

import cdpr_boundary as c

distributed = pytest.importorskip("dask.distributed")


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                       host="127.0.0.1", dashboard_address=None)
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


def designs(k):
    d = c.Robot.builtin("kntu8").to_dict()
    rng = np.random.default_rng(7)
    out = []
    for i in range(k):
        cables = [dict(cable, base=(np.array(cable["base"]) + rng.uniform(-0.05, 0.05, 3)).tolist())
                  for cable in d["cables"]]
        out.append(dict(d, name=f"design-{i}", cables=cables))
    return out


def test_two_hundred_designs_on_two_workers_equal_the_serial_run(client):
    ds = designs(200)
    request = {"slice": {"z": -0.05}}
    serial = c.run_requests(ds, request)
    for chunk in (1, 50):
        parallel = c.sweep(ds, request, client=client, chunk=chunk)
        assert parallel == serial
    assert [a["id"] for a in serial] == list(range(200))
    assert all(a["status"] == "ok" for a in serial)
    # Bit-identical areas, not just equal after rounding.
    areas = np.array([a["result"]["area"] for a in serial])
    again = np.array([a["result"]["area"] for a in c.sweep(ds, request, client=client, chunk=7)])
    assert areas.tobytes() == again.tobytes()


def test_slice_areas_on_dask_arrays_of_designs(client):
    ds = designs(40)
    bases = np.array([[cable["base"] for cable in d["cables"]] for d in ds])
    platforms = np.array([cable["platform"] for cable in ds[0]["cables"]])
    serial, _ = c.slice_areas(bases, platforms, z=-0.05)
    futures = client.map(lambda b: c.slice_areas(b, platforms, z=-0.05)[0], np.array_split(bases, 4))
    parallel = np.concatenate(client.gather(futures))
    assert parallel.tobytes() == serial.tobytes()
