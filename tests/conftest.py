"""Fixtures of the whole suite, and Hypothesis's profile (derandomised where CI is set)."""
import os

import numpy as np
import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)  # the same examples every run
settings.load_profile("ci" if os.environ.get("CI") else "default")


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: a test of several seconds (closed-loop runs, subprocesses); "
                                       "pytest -m 'not slow' is the quick loop")


@pytest.fixture
def rng():
    return np.random.default_rng(20261212)


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    """The four controller FMUs, built once per test session from the checked-in sources."""
    from fmus.build import build_all

    return build_all(tmp_path_factory.mktemp("fmus"), n_modules=3)
