"""Wall time of the audit's default run (run with --benchmark-enable -m benchmark)."""

import pytest

from hil.audit import DEFAULT_FRAMES, AuditOptions, run_audit


@pytest.mark.benchmark(group="audit")
def test_bench_audit_default_run(benchmark):
    """``uavhil audit`` as it runs by default: the paper profile, 200 frames, every log on."""
    result = benchmark.pedantic(run_audit, args=(AuditOptions(),), rounds=5, iterations=1)
    assert result.frames == DEFAULT_FRAMES
