"""The optimisation example, two generations: it improves on kntu8, and the command line confirms
the best design's area from the robot file it wrote."""

import json
import pathlib
import runpy

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_the_example_improves_on_kntu8_and_the_cli_confirms_it(cli, tmp_path, capsys):
    module = runpy.run_path(str(ROOT / "examples" / "python" / "optimise_anchors.py"))
    best, base = module["main"](["--maxiter", "2", "--popsize", "4", "--workers", "2",
                                 "--out", str(tmp_path)])
    assert best > base
    printed = capsys.readouterr().out
    assert "best slice area" in printed
    run = cli(["slice", "-q", "--robot", str(tmp_path / "kntu8-optimised.toml"), "--z", "-0.05",
               "--bounds=-0.5,0.5,-0.5,0.5", "-o", "b.svg"], tmp_path)
    assert run.returncode == 0, run.stderr
    area = json.loads((tmp_path / "b.json").read_text())["workspace"]["area"]
    assert area == best
