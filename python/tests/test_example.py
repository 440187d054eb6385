import pathlib
import subprocess
import sys

EXAMPLE = pathlib.Path(__file__).parents[1] / "examples" / "hyperppo_pendulum.py"


def test_the_tour_trains_selects_and_exports(tmp_path):
    done = subprocess.run([sys.executable, EXAMPLE, "--steps", "8192", "--out", tmp_path / "p.h"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "80 % " in done.stdout and "bytes of flash" in done.stdout
    assert "pendulum_policy_act" in (tmp_path / "p.h").read_text()
