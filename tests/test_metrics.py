"""Settling that means settled (metrics.step_metrics and its batch form): in the band to
the end of the run and long enough after the last entry; a crossing, a slow creep and a
limit cycle are not settled, a damped response is, and both forms agree."""
import math

import numpy as np
import pytest

from mavquad.experiments.batch_metrics import batch_step_metrics
from mavquad.experiments.metrics import HOLD_S, required_hold_s, step_metrics

T = np.arange(0.0, 10.0 + 1e-9, 0.01)          # 10 s at 100 Hz, as the step logs


def both(value, setpoint=1.0, angle=False, t=T):
    """The scalar figure and the batch figure of one response (they must agree)."""
    one = step_metrics(t, value, setpoint, angle=angle)
    many = batch_step_metrics(t, np.column_stack([value, value]), setpoint, angle=angle)
    for field, v in zip(one._fields, one):
        got = getattr(many, field)
        assert np.allclose(got, v, equal_nan=True, rtol=0, atol=1e-12), field
    return one


def test_a_damped_response_settles_when_it_enters_the_band_for_good():
    y = 1.0 - np.exp(-2.0 * T) * np.cos(3.0 * T)
    m = both(y)
    assert m.settled
    entry = T[np.nonzero(np.abs(y - 1.0) > 0.02)[0][-1] + 1]
    assert m.settling_time_s == pytest.approx(entry)
    assert 1.0 < m.settling_time_s < 2.5


def test_a_crossing_in_the_last_samples_is_not_settled():
    # a ramp through the setpoint at 0.4 m/s that happens to be in the band at the end
    # (the paper-3.3 eq. 39 east case: in the band for its last 0.02 s only)
    y = 1.0 + 0.4 * (T - T[-1]) + 0.005
    assert abs(y[-1] - 1.0) < 0.02
    m = both(y)
    assert not m.settled and math.isnan(m.settling_time_s)


def test_a_slow_creep_that_reaches_the_band_late_is_not_settled():
    # creeps in with a 2.4 s time constant: enters the 2 cm band at about 9.4 s of 10
    y = 1.0 - np.exp(-T / 2.4)
    entry = T[np.nonzero(np.abs(y - 1.0) > 0.02)[0][-1] + 1]
    assert T[-1] - entry < HOLD_S
    assert not both(y).settled
    # the same creep flown longer does settle, at the same entry time
    t_long = np.arange(0.0, 20.0 + 1e-9, 0.01)
    m = both(1.0 - np.exp(-t_long / 2.4), t=t_long)
    assert m.settled and m.settling_time_s == pytest.approx(entry)


def test_a_limit_cycle_wider_than_the_band_is_not_settled():
    y = 1.0 + 0.05 * np.sin(2 * math.pi * 0.7 * T)      # +-5 cm around the setpoint forever
    assert not both(y).settled
    # one inside the band is (it never leaves it: settling 0)
    assert both(1.0 + 0.01 * np.sin(2 * math.pi * 0.7 * T), setpoint=1.0).settling_time_s == 0.0


def test_the_hold_is_a_share_of_short_runs():
    assert required_hold_s(10.0) == HOLD_S
    assert required_hold_s(2.0) == pytest.approx(0.4)
    t = np.arange(0.0, 2.0 + 1e-9, 0.01)
    y = np.where(t < 1.5, 0.0, 1.0)                       # in the band for the last 0.5 s
    assert both(y, t=t).settling_time_s == pytest.approx(1.5)
    y = np.where(t < 1.7, 0.0, 1.0)                       # the last 0.3 s only
    assert not both(y, t=t).settled


def test_an_angle_is_judged_on_the_wrapped_error():
    m = both(np.where(T < 1.0, 0.0, -math.pi + 0.001), setpoint=math.pi, angle=True)
    assert m.settled and m.settling_time_s == pytest.approx(1.0)


def test_a_commanded_start_measures_the_step_from_it_not_from_the_noisy_first_value():
    """On realistic sensors the first logged value is the hover noise's: with start= the
    step is the commanded one and an axis commanded to stay has no rise or overshoot
    (mavquad sim --sensors realistic printed a roll "step" of -2.4 deg, 472 % overshoot)."""
    t = np.linspace(0.0, 5.0, 501)
    rng = np.random.default_rng(3)
    north = 1.0 - np.exp(-3.0 * t) + 0.03 * rng.standard_normal(t.size)
    roll = 0.04 * rng.standard_normal(t.size)
    m = step_metrics(t, north, 1.0, start=0.0)
    assert m.step == 1.0
    assert not math.isnan(m.rise_time_s) and m.overshoot_pct < 15.0
    r = step_metrics(t, roll, 0.0, angle=True, start=0.0)
    assert r.step == 0.0 and math.isnan(r.overshoot_pct) and math.isnan(r.rise_time_s)
    # without start the noise's first value is taken for the step
    assert step_metrics(t, roll, 0.0, angle=True).step == pytest.approx(-roll[0])
    # at rest exactly at the start the two agree
    exact = np.where(t == 0.0, 0.0, 1.0 - np.exp(-3.0 * t))
    a, b = step_metrics(t, exact, 1.0), step_metrics(t, exact, 1.0, start=0.0)
    assert a == b
