"""Shared fixtures and the hypothesis profiles: `fast` by default, `slow` with
HYPOTHESIS_PROFILE=slow."""

import os

import numpy as np
import pytest
from hypothesis import settings

import contikin

settings.register_profile("fast", max_examples=60, deadline=None)
settings.register_profile("slow", max_examples=2000, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "fast"))

Q_PAPER = np.array([5.8336, 0.3105, 5.7595, 1.4306])


@pytest.fixture
def robot() -> contikin.Robot:
    return contikin.Robot.paper()


def random_configs(n: int, seed: int = 0, theta_max: float = np.pi / 2, n_segments: int = 2) -> np.ndarray:
    """Random configurations inside the limits, (n, 2 * n_segments)."""
    rng = np.random.default_rng(seed)
    q = np.empty((n, 2 * n_segments))
    q[:, 0::2] = rng.uniform(0, 2 * np.pi, (n, n_segments))
    q[:, 1::2] = rng.uniform(0, theta_max, (n, n_segments))
    return q
