"""pytest-benchmark configuration of the benchmark suite (run it with ``bridgevib bench``)."""

import pytest


def pytest_addoption(parser):
    parser.addoption(
        "--bench-quick",
        action="store_true",
        help="the quick suite: fewer rounds, small sweeps, no cold start or 100k sweep",
    )


@pytest.fixture(scope="session")
def quick(request) -> bool:
    return bool(request.config.getoption("--bench-quick"))


@pytest.fixture(scope="session")
def rounds(quick) -> int:
    return 10 if quick else 20
