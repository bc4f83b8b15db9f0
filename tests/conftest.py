import numpy as np
import pytest

from fxtrbf.robot.model import RobotModel


@pytest.fixture(scope="session")
def paper_arm():
    return RobotModel.load("paper_arm")


@pytest.fixture(scope="session")
def ur5():
    return RobotModel.load("ur5")


@pytest.fixture(scope="session")
def panda():
    return RobotModel.load("panda")


def random_states(robot, count, seed):
    """Seeded random (q, v, a) inside the joint limits."""
    rng = np.random.default_rng(seed)
    low = np.maximum(robot.lower_position_limit, -np.pi)
    high = np.minimum(robot.upper_position_limit, np.pi)
    for _ in range(count):
        yield rng.uniform(low, high), rng.uniform(-2, 2, robot.n), rng.uniform(-5, 5, robot.n)


def pytest_sessionstart(session):
    """Compile (or load) every kernel once, in the foreground: a fresh machine's first tests
    would otherwise run the Python loop while a background compile takes a core."""
    from fxtrbf.sim.kernels import warm_up

    warm_up()
