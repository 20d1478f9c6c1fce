"""The command line refuses bad input with one line and exit status 2, never a traceback."""

import subprocess
import sys

import pytest


def uavhil(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "hil.cli", *args], capture_output=True,
                          text=True, timeout=120, cwd=cwd)


@pytest.mark.parametrize("text, expected", [
    ("[radio]\ndistance_m = -5\n", "[radio]: distance_m = -5 is not allowed"),
    ("[radio\ndistance_m = 5\n", "malformed TOML"),
])
def test_bad_scenario_is_one_line_and_exit_2(tmp_path, text, expected):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    result = uavhil("run", "--scenario", str(path), "--out", str(tmp_path / "out"))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0] and str(path) in lines[0]
    assert "Traceback" not in result.stderr


def test_bad_option_value_names_the_option():
    result = uavhil("run", "--seed", "-3", "--quick")
    assert result.returncode == 2
    assert "seed = -3 is not allowed" in result.stderr and "Traceback" not in result.stderr


def test_help_lists_the_commands():
    result = uavhil("--help")
    assert result.returncode == 0
    for command in ("run", "wiring"):
        assert command in result.stdout
