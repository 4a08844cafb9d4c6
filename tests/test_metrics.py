import numpy as np
import pytest

from hrsf_drake.metrics import measure_cycle_time


def test_cycle_time_from_leaving_home_to_returning():
    t = np.arange(0, 10, 0.01)
    home = np.zeros(7)
    q = np.zeros((len(t), 7))
    moving = (t >= 1.0) & (t < 7.5)
    q[moving, 3] = 0.5
    cycle = measure_cycle_time(t, q, home)
    assert cycle.start == pytest.approx(1.0)
    assert cycle.end == pytest.approx(7.5)
    assert cycle.duration == pytest.approx(6.5)
    assert cycle.returned_home
    # 7 x N input works too.
    assert measure_cycle_time(t, q.T, home).duration == pytest.approx(6.5)


def test_cycle_time_flags_a_robot_that_never_came_back():
    t = np.arange(0, 5, 0.01)
    q = np.zeros((len(t), 7))
    q[t > 1, 0] = 0.2
    cycle = measure_cycle_time(t, q, np.zeros(7))
    assert not cycle.returned_home
    assert cycle.end == t[-1]
    with pytest.raises(ValueError, match="never left"):
        measure_cycle_time(t, np.zeros((len(t), 7)), np.zeros(7))
    with pytest.raises(ValueError, match="shape"):
        measure_cycle_time(t, np.zeros((3, 7)), np.zeros(7))
