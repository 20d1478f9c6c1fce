"""pytest fixtures for hardware-in-the-loop tests of the whole chain (docs/hil-suite.md).

Load it as a pytest plugin in one of three ways: nothing to do once uav-hil is installed (its
``pytest11`` entry point ``hil.testing`` loads it), ``pytest_plugins = ["hil.testing"]`` in the
top-level ``conftest.py``, or ``pytest -p hil.testing``.

Fixtures:

* ``rig``: :func:`emulator.rigs.paper_rig`, options from ``@pytest.mark.hil_rig(seed=..., ...)``;
* ``chain``: :func:`hil.chain.build_chain`, booted, options from
  ``@pytest.mark.hil_chain(seed=..., profile=..., calibrated=..., ...)``; ``calibrated=True`` runs
  the emulated calibration procedures first (a dict overrides their ``[calibration]`` settings);
* ``firmware``: the UAV firmware of that chain;
* ``scenario``: a factory that builds a :class:`hil.scenario.Scenario` from a TOML string or
  keyword tables, runs it and returns a :class:`ScenarioRun` (result and report); identical
  scenarios run once per test process and are shared, so treat runs as read-only;
* ``golden``: exact comparison of figures with ``golden/<name>.json`` beside the test module;
  ``pytest --update-goldens`` rewrites the files and prints what changed.

Heavy modules are imported inside the fixtures, so loading the plugin costs nothing.
"""

from __future__ import annotations

import json
import math
import time
import tomllib
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

from emulator.errors import ConfigError

UPDATE_OPTION = "--update-goldens"
GOLDEN_PROPERTY = "hil_golden_update"


# -- plugin hooks ---------------------------------------------------------------------------------
def pytest_addoption(parser: pytest.Parser) -> None:
    group = parser.getgroup("uavhil", "uav-hil HIL fixtures")
    group.addoption(UPDATE_OPTION, action="store_true", default=False,
                    help="rewrite the golden files the tests compare with, and print what "
                         "changed (review the diff before committing it)")


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line("markers", "hil_rig(**options): options of the `rig` fixture "
                                       "(emulator.rigs.paper_rig keywords, seed=0 by default)")
    config.addinivalue_line("markers", "hil_chain(**options): options of the `chain` fixture "
                                       "(seed, profile, calibrated, hil.chain.build_chain "
                                       "keywords)")


def pytest_terminal_summary(terminalreporter: Any) -> None:
    """List golden-file updates (reports carry them, so pytest-xdist workers' appear too)."""
    updates = [value for reports in terminalreporter.stats.values() for report in reports
               if getattr(report, "when", None) == "call"
               for key, value in getattr(report, "user_properties", ())
               if key == GOLDEN_PROPERTY]
    if not updates:
        return
    terminalreporter.section("golden files updated (review with git diff before committing)")
    for text in updates:
        terminalreporter.write_line(text)


# -- rig, chain, firmware -------------------------------------------------------------------------
def _marker_options(request: pytest.FixtureRequest, name: str) -> dict[str, Any]:
    marker = request.node.get_closest_marker(name)
    if marker is None:
        return {}
    if marker.args:
        raise ConfigError(f"@pytest.mark.{name}", marker.args, "keyword options only")
    return dict(marker.kwargs)


def check_keywords(marker: str, options: dict[str, Any], *functions: Callable[..., Any],
                   extra: tuple[str, ...] = ()) -> None:
    """Refuse a marker option that none of ``functions`` takes, naming what is allowed."""
    import inspect

    allowed = set(extra)
    for function in functions:
        allowed |= {name for name, parameter in inspect.signature(function).parameters.items()
                    if parameter.kind in (parameter.POSITIONAL_OR_KEYWORD,
                                          parameter.KEYWORD_ONLY)}
    for key in options:
        if key not in allowed:
            raise ConfigError(f"@pytest.mark.{marker}({key}=...)", options[key],
                              f"an option of {', '.join(sorted(allowed))}")


@pytest.fixture
def rig(request: pytest.FixtureRequest) -> Any:
    """The paper's rig (:func:`emulator.rigs.paper_rig`) with ``@pytest.mark.hil_rig`` options."""
    from emulator.rigs import paper_rig

    options = _marker_options(request, "hil_rig")
    check_keywords("hil_rig", options, paper_rig)
    seed = options.pop("seed", 0)
    return paper_rig(seed, **options)


def calibration_settings(calibrated: bool | dict[str, Any]) -> dict[str, Any] | None:
    """The ``[calibration]`` settings a ``calibrated`` option asks for (None: no calibration)."""
    from hil.scenario import CALIBRATION, parse_scenario

    if calibrated is False:
        return None
    if calibrated is True:
        return {key: spec.default for key, spec in CALIBRATION.items()}
    if isinstance(calibrated, dict):
        return parse_scenario({"calibration": calibrated}, "hil_chain(calibrated=...)").calibration
    raise ConfigError("calibrated", calibrated, "True, False or a dict of [calibration] settings")


def make_chain(seed: int = 0, profile: Any = "paper", calibrated: bool | dict[str, Any] = False,
               **options: Any) -> Any:
    """A booted chain (:func:`hil.chain.build_chain`), calibrated by the emulated procedures
    when ``calibrated`` says so; what the ``chain`` fixture builds."""
    from hil.calibrate import calibrate
    from hil.chain import build_chain
    from hil.profiles import TimingProfile
    from hil.profiles import profile as named_profile

    settings = calibration_settings(calibrated)
    timing = profile if isinstance(profile, TimingProfile) else named_profile(profile)
    chain = build_chain(seed, timing, **options)
    if settings is not None:
        calibrate(chain, settings)
    return chain


@pytest.fixture
def chain(request: pytest.FixtureRequest) -> Any:
    """A booted :class:`hil.chain.Chain` with ``@pytest.mark.hil_chain`` options."""
    from hil.chain import build_chain

    options = _marker_options(request, "hil_chain")
    check_keywords("hil_chain", options, build_chain, extra=("calibrated",))
    return make_chain(**options)


@pytest.fixture
def firmware(chain: Any) -> Any:
    """The UAV firmware (:class:`drivers.uav_firmware.UAVFirmware`) of the ``chain`` fixture."""
    return chain.uav


# -- scenarios ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ScenarioRun:
    """One scenario run: the bench's result, its report (no ``host`` key) and the bench."""

    scenario: Any  # hil.scenario.Scenario
    result: Any  # hil.bench.BenchResult
    report: dict[str, Any]
    bench: Any  # hil.bench.Bench, with its chain as the run left it
    wall_s: float

    def report_json(self) -> str:
        """``report.json`` as ``uavhil run`` writes it, without the host-dependent ``host``."""
        return report_text(self.report)

    def figure(self, path: str) -> Any:
        """A report value by dotted path, e.g. ``run.figure("static.pitch.std_deg")``."""
        value: Any = self.report
        for part in path.split("."):
            value = value[int(part)] if isinstance(value, list) else value[part]
        return value


def report_text(report: dict[str, Any]) -> str:
    """The canonical text of a report: sorted keys, two-space indent, as ``uavhil run``."""
    return json.dumps(report, indent=2, sort_keys=True) + "\n"


def run_scenario(scenario: Any) -> ScenarioRun:
    """Run ``scenario`` on a new bench and build its report."""
    from hil.bench import Bench
    from hil.report import build_report

    start = time.perf_counter()
    bench = Bench(scenario)
    result = bench.run()
    report = build_report(result)
    return ScenarioRun(scenario, result, report, bench, time.perf_counter() - start)


def parse_scenario_text(text: str, source: str = "<test TOML>") -> Any:
    """A scenario from TOML text; malformed TOML is a one-line ScenarioError."""
    from hil.scenario import parse_scenario
    from hil.schema import ScenarioError

    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, f"malformed TOML: {exc}") from None
    return parse_scenario(data, source)


class ScenarioFactory:
    """Builds and runs scenarios; runs of identical scenarios are shared through ``cache``."""

    def __init__(self, cache: dict[str, ScenarioRun] | None = None) -> None:
        self.cache = cache if cache is not None else {}

    def __call__(self, toml: str | None = None, /, **tables: Any) -> ScenarioRun:
        """Run the scenario a TOML string, or keyword tables (``seed``, ``rig``, ``radio``,
        ``calibration``, ``phase`` ...: the same names and values as a scenario file), give."""
        from hil.scenario import parse_scenario

        if toml is not None and tables:
            raise ConfigError("scenario", sorted(tables), "a TOML string or keyword tables, "
                                                          "not both")
        if toml is not None:
            return self.run(parse_scenario_text(toml))
        return self.run(parse_scenario(tables, "<test scenario>"))

    def paper(self, quick: bool = True, seed: int = 0) -> ScenarioRun:
        """The paper's bench (:func:`hil.scenario.paper_bench`)."""
        from hil.scenario import paper_bench

        return self.run(paper_bench(quick=quick, seed=seed))

    def run(self, scenario: Any) -> ScenarioRun:
        """Run a :class:`hil.scenario.Scenario` (or return the shared earlier run of it)."""
        key = repr(scenario)
        if key not in self.cache:
            self.cache[key] = run_scenario(scenario)
        return self.cache[key]


@pytest.fixture(scope="session")
def hil_scenario_runs() -> dict[str, ScenarioRun]:
    """Runs shared by every test of this process, keyed by their scenario."""
    return {}


@pytest.fixture
def scenario(hil_scenario_runs: dict[str, ScenarioRun]) -> ScenarioFactory:
    """Build, run and report scenarios: ``scenario(toml)``, ``scenario(**tables)``,
    ``scenario.paper(quick=True, seed=0)``."""
    return ScenarioFactory(hil_scenario_runs)


# -- golden files ---------------------------------------------------------------------------------
def flatten(value: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """(dotted path, leaf) pairs of nested dicts and lists."""
    if isinstance(value, dict):
        for key in sorted(value):
            yield from flatten(value[key], f"{prefix}{key}.")
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield from flatten(item, f"{prefix}{index}.")
    else:
        yield prefix[:-1], value


def differences(expected: Any, actual: Any) -> list[str]:
    """One line per leaf that differs: ``path: expected -> actual`` (exact, repr)."""
    old, new = dict(flatten(expected)), dict(flatten(actual))
    lines = []
    for path in sorted(old.keys() | new.keys()):
        a, b = old.get(path, "<absent>"), new.get(path, "<absent>")
        same = a == b or (isinstance(a, float) and isinstance(b, float)
                          and math.isnan(a) and math.isnan(b))
        if not same:
            lines.append(f"  {path}: {a!r} -> {b!r}")
    return lines


def recording_environment() -> dict[str, str]:
    """What a golden file records about where it was written (shown when figures differ)."""
    import platform
    import sys

    import numpy

    return {"python": sys.version.split()[0], "numpy": numpy.__version__,
            "machine": platform.machine(), "system": platform.system()}


class Golden:
    """Figures pinned in ``directory/<name>.json``, compared exactly.

    The bench is deterministic (same seed, same bits), so a tolerance of zero is right: any
    difference is a change of behaviour. When the change is intended, ``update=True``
    (``pytest --update-goldens``) rewrites the file and ``record`` receives the differences.
    """

    def __init__(self, directory: Path, *, update: bool = False, nodeid: str = "",
                 record: Callable[[str], None] | None = None) -> None:
        self.directory = Path(directory)
        self.update = update
        self.nodeid = nodeid
        self.record = record or (lambda text: None)

    def path(self, name: str) -> Path:
        return self.directory / f"{name}.json"

    def check(self, name: str, figures: dict[str, Any]) -> None:
        """Fail unless ``figures`` equal the golden file's (exactly, after a JSON round trip)."""
        figures = json.loads(json.dumps(figures))
        path = self.path(name)
        stored = json.loads(path.read_text()) if path.exists() else None
        expected = stored["figures"] if stored is not None else None
        if self.update:
            if expected != figures:
                self.directory.mkdir(parents=True, exist_ok=True)
                document = {"figures": figures, "recorded_with": recording_environment()}
                path.write_text(json.dumps(document, indent=2, sort_keys=True) + "\n")
                if expected is None:
                    self.record(f"{path}: new file, {len(dict(flatten(figures)))} figures")
                else:
                    changes = differences(expected, figures)
                    self.record(f"{path}: {len(changes)} figure(s) changed\n"
                                + "\n".join(changes))
            return
        how = f"python -m pytest '{self.nodeid or path.parent}' {UPDATE_OPTION}"
        if stored is None:
            pytest.fail(f"no golden file {path}; write it with `{how}` and review it", False)
        changes = differences(expected, figures)
        if changes:
            where = ""
            if stored.get("recorded_with") != recording_environment():
                where = (f"\n(the file was recorded with {stored.get('recorded_with')}, this run "
                         f"uses {recording_environment()}: a different libm or numpy can change "
                         "the last bits)")
            pytest.fail(f"{len(changes)} figure(s) differ from {path} (golden -> now):\n"
                        + "\n".join(changes) + where
                        + f"\nIf the change is intended, update the file with `{how}` "
                          "and review the diff before committing it.", False)


@pytest.fixture
def golden(request: pytest.FixtureRequest) -> Golden:
    """Golden files in ``golden/`` beside the test module (see :class:`Golden`)."""
    node = request.node
    return Golden(Path(request.path).parent / "golden",
                  update=request.config.getoption(UPDATE_OPTION), nodeid=node.nodeid,
                  record=lambda text: node.user_properties.append((GOLDEN_PROPERTY, text)))
