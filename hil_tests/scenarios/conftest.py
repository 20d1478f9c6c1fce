"""The paper's bench, run once per test process and shared by the scenario tests.

``quick_bench`` is the quick bench at seed 0 (a few seconds, default suite); ``full_bench`` the
whole paper bench (``long``). ``paper_run`` gives each in turn, so a test written once checks
both. Runs go through the ``scenario`` factory's shared cache: a test asking the factory for
the same scenario gets the same run.
"""

import pytest

from hil.testing import ScenarioFactory, ScenarioRun

SEED = 0


@pytest.fixture(scope="session")
def quick_bench(hil_scenario_runs) -> ScenarioRun:
    return ScenarioFactory(hil_scenario_runs).paper(quick=True, seed=SEED)


@pytest.fixture(scope="session")
def full_bench(hil_scenario_runs) -> ScenarioRun:
    return ScenarioFactory(hil_scenario_runs).paper(quick=False, seed=SEED)


@pytest.fixture(scope="session", params=["quick", pytest.param("full", marks=pytest.mark.long)])
def paper_run(request) -> ScenarioRun:
    return request.getfixturevalue(f"{request.param}_bench")
