"""Same seed, same bits: report.json is identical apart from ``host``, across runs, across
processes and under pytest-xdist; another seed gives another report."""

import json
import os
import subprocess
import sys
from pathlib import Path

from hil.cli import main
from hil.testing import parse_scenario_text, report_text, run_scenario

ROOT = Path(__file__).resolve().parents[2]
TINY_SEEDS = (0, 1, 2, 3)


def tiny_scenario_toml(seed: int) -> str:
    """Every part of the bench, briefly: calibration, each kind of motion, two radio runs."""
    phases = "".join(f"[[phase]]\nname = '{kind}'\nkind = '{kind}'\nsamples = 60\n"
                     f"prepare_s = 0.3\n" for kind in ("static", "vibration", "turntable"))
    return (f"seed = {seed}\n[calibration]\nface_hold_s = 0.4\ngyro_still_s = 0.2\n"
            f"mag_tumble_s = 5.0\n[radio]\ndistance_m = [100.0, 200.0]\npackets = 150\n{phases}")


def test_uavhil_run_twice_with_one_seed_writes_the_same_report_but_host(quick_bench, tmp_path,
                                                                        capsys):
    assert main(["run", "--quick", "--seed", "0", "--no-plots", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    written = json.loads((tmp_path / "report.json").read_text())
    assert set(written.pop("host")) >= {"wall_s", "machine", "python"}
    assert report_text(written) == quick_bench.report_json()


def test_another_seed_gives_another_report(quick_bench, scenario):
    other = scenario.paper(quick=True, seed=1)
    assert other.report_json() != quick_bench.report_json()
    assert other.report["static"]["pitch"]["std_deg"] != quick_bench.report["static"]["pitch"][
        "std_deg"]


def test_pytest_xdist_workers_give_the_reports_of_a_serial_run(tmp_path):
    """Tiny scenarios run in two pytest-xdist worker processes (each with its own string-hash
    seed) write the same bytes as the same scenarios run here."""
    for seed in TINY_SEEDS:
        (tmp_path / f"tiny-{seed}.toml").write_text(tiny_scenario_toml(seed))
    (tmp_path / "pytest.ini").write_text("[pytest]\n")
    (tmp_path / "test_tiny.py").write_text(
        "from pathlib import Path\n\nimport pytest\n\n"
        "from hil.testing import parse_scenario_text, run_scenario\n\n"
        "HERE = Path(__file__).parent\n\n\n"
        f"@pytest.mark.parametrize('seed', {TINY_SEEDS!r})\n"
        "def test_write_report(seed):\n"
        "    text = (HERE / f'tiny-{seed}.toml').read_text()\n"
        "    run = run_scenario(parse_scenario_text(text))\n"
        "    (HERE / f'report-{seed}.json').write_text(run.report_json())\n")
    env = {k: v for k, v in os.environ.items()
           if not k.startswith("PYTEST_") and k != "PYTHONHASHSEED"}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    env["PYTEST_DISABLE_PLUGIN_AUTOLOAD"] = "1"  # only the plugins named here: faster start
    done = subprocess.run([sys.executable, "-m", "pytest", "-v", "-n", "2", "-p", "xdist.plugin",
                           "-p", "no:cacheprovider", "test_tiny.py"],
                          cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    # xdist's first batch gives each of the two workers two of the four tests
    assert "[gw0]" in done.stdout and "[gw1]" in done.stdout, done.stdout
    assert f"{len(TINY_SEEDS)} passed" in done.stdout
    for seed in TINY_SEEDS:
        serial = run_scenario(parse_scenario_text(tiny_scenario_toml(seed))).report_json()
        assert (tmp_path / f"report-{seed}.json").read_text() == serial, seed



def _suspended():
    yield 1


def _leave_generators_to_the_collector():
    """A routine that leaves suspended generators in reference cycles, then allocates enough
    for the interpreter to start a collection, which closes them."""
    for _ in range(50):
        holder = {"generator": _suspended()}
        holder["self"] = holder
        next(holder["generator"])
    blocks = []
    for _ in range(5000):
        blocks.append([])


def test_a_routines_counted_calls_do_not_include_what_a_collection_runs():
    """Counting a routine's operations (hil.costs) counts the calls the routine makes. A
    collection during the count runs finalisers (a suspended generator's close) that are no
    part of it, and they would change the modelled time of every frame after it."""
    import gc

    from hil.costs import count_routine

    def counted(params):
        return dict(count_routine(_leave_generators_to_the_collector, params,
                                  lambda ops: _leave_generators_to_the_collector).items())

    collecting = counted("collections on")
    gc.disable()
    try:
        without = counted("collections off")
    finally:
        gc.enable()
    assert collecting == without
    assert collecting["call"] == 1 + 50  # the routine and the first resumption of each generator
