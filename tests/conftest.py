"""Test fixtures: a Taichi runtime on ``$TAICHI_SPH_ARCH`` (default cpu) at a chosen precision."""

from __future__ import annotations

import pytest

from taichi_sph import runtime


def start(precision: str = "f32") -> runtime.Runtime:
    """Make sure Taichi runs on the test arch at ``precision``, restarting it only if needed."""
    arch = runtime.default_arch()
    if runtime.is_running():
        rt = runtime.current()
        if rt.requested_arch == arch and rt.precision == precision:
            return rt
    return runtime.init(arch, precision, quiet=True)


@pytest.fixture
def ti_f32():
    return start("f32")


@pytest.fixture
def ti_f64():
    return start("f64")


@pytest.fixture(params=["f32", "f64"])
def precision(request):
    start(request.param)
    return request.param
