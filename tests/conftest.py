"""Shared fixtures."""

import pytest

from material import params


@pytest.fixture(scope="session")
def table7() -> params.Material:
    return params.load("table7")


@pytest.fixture(scope="session")
def table3() -> params.Material:
    return params.load("table3")
