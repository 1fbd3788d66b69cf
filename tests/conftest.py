"""Fixtures of the integration tests: one private ROS context and executor per test."""

import os
import pathlib
import sys

import pytest

sys.path.insert(0, os.path.dirname(__file__))

from harness import RosTestEnv  # noqa: E402

REPO_ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture
def ros_env():
    """A :class:`harness.RosTestEnv`, closed after the test."""
    env = RosTestEnv()
    try:
        yield env
    finally:
        env.close()


@pytest.fixture
def repo_root():
    return REPO_ROOT
