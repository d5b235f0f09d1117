"""The package's API against the command line and the library's own single calls."""

import json
import math
import pathlib
import pickle

import numpy as np
import pytest

import cdpr_boundary as c


def test_the_readme_one_liner_prints_the_cli_area_to_all_digits(cli, tmp_path):
    area = c.Robot.builtin("kntu8").slice(z=-0.05).area
    run = cli(["slice", "-q", "--z", "-0.05", "-o", "k.svg"], tmp_path)
    assert run.returncode == 0, run.stderr
    doc = json.loads((tmp_path / "k.json").read_text())
    assert repr(area) == repr(doc["workspace"]["area"])


@pytest.mark.parametrize(
    "robot, args, kwargs",
    [
        ("kntu8", ["--z", "-0.05"], {"z": -0.05}),
        ("ipanema1", ["--z", "1", "--orientation", "0,0,10"], {"z": 1.0, "orientation": [0, 0, 10]}),
        ("kntu-planar", ["--orientation", "15"], {"orientation": 15}),
        ("point-tetra", ["--x", "0.3"], {"x": 0.3}),
    ],
)
def test_json_is_the_cli_file_byte_for_byte(cli, tmp_path, robot, args, kwargs):
    run = cli(["slice", "-q", "--robot", robot, *args, "-o", "s.svg"], tmp_path)
    assert run.returncode == 0, run.stderr
    s = c.Robot.builtin(robot).slice(**kwargs)
    assert s.json() == (tmp_path / "s.json").read_text()


def test_regions_are_closed_polylines_whose_area_is_the_slices():
    s = c.Robot.builtin("point-square").slice()
    assert s.axes == ("x", "y")
    assert math.isclose(s.area, 4.0, rel_tol=0, abs_tol=1e-9)
    (outer, holes), = s.regions
    assert outer.dtype == np.float64 and outer.shape[1] == 2 and holes == []
    x, y = outer[:, 0], outer[:, 1]
    shoelace = 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)
    assert math.isclose(shoelace, 4.0, abs_tol=1e-6)
    assert s.contains(0.0, 0.0) and not s.contains(1.2, 0.0)
    assert s.svg().startswith("<svg")


def test_robots_load_convert_and_pickle(tmp_path):
    k = c.Robot.builtin("kntu8")
    assert (k.name, k.kind, k.cable_count, k.dof) == ("kntu8", "spatial", 8, 6)
    d = k.to_dict()
    assert c.Robot.from_dict(d) == k
    assert pickle.loads(pickle.dumps(k)) == k
    path = tmp_path / "k.toml"
    path.write_text(k.to_toml())
    loaded = c.Robot.load(path)
    assert loaded.fingerprint == k.fingerprint
    assert "kntu8" in c.builtin_names()


def test_pose_is_the_cli_document(cli, tmp_path):
    rep = c.Robot.builtin("kntu8").pose([0.05, 0.02, -0.05])
    run = cli(["pose", "--at", "0.05,0.02,-0.05", "--json"], tmp_path)
    assert run.returncode == 0, run.stderr
    assert rep == json.loads(run.stdout)
    assert rep["wrench_closure"] is True


def test_mesh_of_the_tetrahedron_has_volume_one_sixth(tmp_path):
    m = c.Robot.builtin("point-tetra").mesh()
    assert math.isclose(m.volume, 1 / 6, abs_tol=1e-9)
    v, f, lab = m.vertices, m.faces, m.labels
    assert v.dtype == np.float64 and v.shape[1] == 3
    assert f.dtype == np.uint32 and f.shape[1] == 3 and f.max() < len(v)
    assert lab.shape == (len(f),) and set(lab.tolist()) <= {0, 1, 2, 3}
    # The signed volume from the arrays themselves.
    a, b, cc = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    assert math.isclose(np.einsum("ij,ij->i", a, np.cross(b, cc)).sum() / 6, 1 / 6, abs_tol=1e-9)
    m.write_stl(tmp_path / "t.stl")
    assert (tmp_path / "t.stl").stat().st_size == 84 + 50 * len(f)
    assert json.loads(m.json())["volume"] == m.volume


def _kntu8_designs(k, seed):
    d = c.Robot.builtin("kntu8").to_dict()
    bases = np.array([cable["base"] for cable in d["cables"]])
    platforms = np.array([cable["platform"] for cable in d["cables"]])
    rng = np.random.default_rng(seed)
    designs = bases[None, :, :] + rng.uniform(-0.05, 0.05, size=(k, 8, 3))
    return designs, platforms, d


def test_slice_areas_equal_one_slice_per_design():
    designs, platforms, d = _kntu8_designs(6, 1)
    areas, status = c.slice_areas(designs, platforms, z=-0.05, bounds=[-0.5, 0.5, -0.5, 0.5])
    assert areas.dtype == np.float64 and status.dtype == np.int8
    assert status.tolist() == [0] * 6
    for i in range(6):
        robot = dict(d, name=f"design-{i}", cables=[
            {"base": designs[i, j].tolist(), "platform": platforms[j].tolist()} for j in range(8)])
        robot.pop("bounds", None)
        one = c.Robot.from_dict(robot).slice(z=-0.05, bounds=[-0.5, 0.5, -0.5, 0.5]).area
        assert areas[i] == one
    # Platforms per design give the same answer as shared ones.
    per = np.broadcast_to(platforms, designs.shape)
    again, _ = c.slice_areas(designs, per, z=-0.05, bounds=[-0.5, 0.5, -0.5, 0.5])
    assert np.array_equal(areas, again)


def test_misaligned_and_non_float_arrays_are_accepted():
    designs, platforms, _ = _kntu8_designs(3, 2)
    # Float64 values one byte off their alignment, as a pickled buffer can arrive.
    buf = bytearray(designs.size * 8 + 1)
    view = np.frombuffer(buf, dtype=np.float64, count=designs.size, offset=1).reshape(designs.shape)
    view[...] = designs
    assert not view.flags.aligned
    a1, _ = c.slice_areas(view, platforms.tolist(), z=-0.05)
    a2, _ = c.slice_areas(designs, platforms, z=-0.05)
    assert np.array_equal(a1, a2)
    a3, _ = c.slice_areas(np.asfortranarray(designs).astype(np.float32).astype(np.float64), platforms, z=-0.05)
    assert a3.shape == (3,)


def test_a_bad_design_is_nan_with_its_status_not_an_exception():
    tri = np.array([[[0, 0], [1, 0], [0, 1]], [[0, 0], [0, 0], [0, 0]], [[0, 0], [2, 0], [0, 2]]], dtype=float)
    areas, status = c.slice_areas(tri, bounds=[0, 2, 0, 2])
    assert areas[0] == 0.5 and areas[2] == 2.0
    assert math.isnan(areas[1]) and status.tolist() == [0, 2, 0]


def test_errors_raise_the_classes_of_the_exit_codes():
    with pytest.raises(c.BadInputError) as e:
        c.Robot.builtin("kntu9")
    assert isinstance(e.value, ValueError) and "kntu8" in str(e.value)
    k = c.Robot.builtin("kntu8")
    with pytest.raises(ValueError, match="3 angles"):
        k.slice(z=0, orientation=[1, 2])
    with pytest.raises(ValueError, match="at most one of x, y and z"):
        k.slice(x=0, z=0)
    with pytest.raises(ValueError, match="tolerance"):
        k.slice(z=0, tolerance=-1)
    with pytest.raises(c.BadInputError):
        c.Robot.load("/no/such/robot.toml")
    with pytest.raises(ValueError, match="bases"):
        c.slice_areas(np.zeros((2, 3)))
    assert issubclass(c.InternalError, RuntimeError)


def test_batch_is_the_cli_batch(cli, tmp_path):
    lines = '{"id": 1, "slice": {"z": -0.05}}\nnot json\n{"id": 3, "robot": "ipanema1", "slice": {"z": 1}}\n'
    run = cli(["batch"], tmp_path, input=lines)
    assert run.returncode == 2
    assert c.batch(lines) == run.stdout
    answers = c.run_requests([c.Robot.builtin("kntu8"), "ipanema1"], {"slice": {"z": -0.05}})
    assert [a["status"] for a in answers] == ["ok", "ok"]
    assert answers[0]["result"]["area"] == c.Robot.builtin("kntu8").slice(z=-0.05).area


def test_a_feasible_slice_is_the_cli_file_byte_for_byte(cli, tmp_path):
    request = {"force_min": 10, "force_max": 500, "payload": 10}
    run = cli(["slice", "-q", "--z", "-0.05", "--feasible", "--force-min", "10",
               "--force-max", "500", "--payload", "10", "-o", "f.svg"], tmp_path)
    assert run.returncode == 0, run.stderr
    s = c.Robot.builtin("kntu8").slice(z=-0.05, feasible=request)
    assert isinstance(s, c.FeasibleSlice)
    assert s.json() == (tmp_path / "f.json").read_text()
    assert s.svg() == (tmp_path / "f.svg").read_text()
    assert 0.35 < s.area < 0.36 and s.controllable_area == pytest.approx(0.350622931, abs=1e-9)
    assert s.contains(0.0, 0.0) and not s.contains(0.45, 0.45)
    assert all(len(cables) == 5 and sign in (1, -1) for cables, sign in s.facets)


def test_a_feasible_pose_has_its_margin_and_its_lp_verdict():
    rep = c.Robot.builtin("kntu8").pose([0, 0, 0], feasible={"force_min": 10, "force_max": 500, "payload": 10})
    assert rep["feasible"] and rep["lp_feasible"] and rep["margin"] > 0
    assert len(rep["facet_cables"]) == 5 and len(rep["tensions"]) == 8
    with pytest.raises(c.BadInputError, match="force_max"):
        c.Robot.builtin("kntu8").pose([0, 0, 0], feasible={"payload": 10})
    with pytest.raises(c.BadInputError, match="unknown field"):
        c.Robot.builtin("kntu8").slice(z=0, feasible={"force_max": 100, "bogus": 1})


def test_a_crane_of_n_cables_loads_and_its_feasible_slice_is_the_anchors_triangle():
    # tests/data/feasible-point-crane.toml: a point mass under three anchors at z = 2 (m = n = 3).
    root = pathlib.Path(__file__).resolve().parents[2]
    crane = c.Robot.load(root / "tests" / "data" / "feasible-point-crane.toml")
    assert (crane.cable_count, crane.dof) == (3, 3)
    assert crane.slice(z=0).area == 0.0
    s = crane.slice(z=0, feasible={"force_min": 0, "force_max": 1e9, "payload": 10})
    assert abs(s.area - 1.5) < 1e-9
    stats = json.loads(s.json())["stats"]
    assert stats["followed_loops"] == 0 and not stats["missed"]
