"""One property, two tests: a quick run in the default suite and thousands of examples under
the ``long`` marker (``python -m pytest -m long hil_tests/faults``)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest
from hypothesis import given, settings

QUICK_EXAMPLES = 30
LONG_EXAMPLES = 3000


def quick_and_long(**strategies: Any) -> Callable[[Callable[..., None]], tuple[Any, Any]]:
    """``test_x, test_x_long = quick_and_long(data=st...)(property)``."""
    def make(prop: Callable[..., None]) -> tuple[Any, Any]:
        quick = settings(max_examples=QUICK_EXAMPLES)(given(**strategies)(prop))
        long = pytest.mark.long(settings(max_examples=LONG_EXAMPLES)(given(**strategies)(prop)))
        return quick, long
    return make
