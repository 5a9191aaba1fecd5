"""Land detector: contact flag at once; low thrust + still for the trigger time; in air otherwise."""
from firmware_sim.commander.land_detector import LandDetector

HOVER = 14.6


def test_contact_flag_means_landed_at_once():
    d = LandDetector(0.6, 0.3, 1.0, landed=False)
    assert d.update(0, True, 0.0, HOVER, HOVER)


def test_low_thrust_and_still_needs_the_trigger_time():
    d = LandDetector(0.6, 0.3, 1.0, landed=False)
    t = 0
    assert not d.update(t, False, 0.0, 0.2 * HOVER, HOVER)
    t += 900_000
    assert not d.update(t, False, 0.05, 0.2 * HOVER, HOVER)
    t += 200_000
    assert d.update(t, False, 0.05, 0.2 * HOVER, HOVER)


def test_motion_or_thrust_restarts_the_timer_and_means_in_air():
    d = LandDetector(0.6, 0.3, 1.0, landed=False)
    d.update(0, False, 0.0, 0.1 * HOVER, HOVER)
    d.update(800_000, False, 1.0, 0.1 * HOVER, HOVER)        # descending: not still
    assert not d.update(1_500_000, False, 0.0, 0.1 * HOVER, HOVER)
    assert d.update(2_600_000, False, 0.0, 0.1 * HOVER, HOVER)
    assert not d.update(2_620_000, False, 0.0, HOVER, HOVER)   # hover thrust, off the ground


def test_hovering_never_counts_as_landed():
    d = LandDetector(0.6, 0.3, 1.0, landed=True)
    for i in range(200):
        assert not d.update(i * 20_000, False, 0.0, HOVER, HOVER)


def test_nan_inputs_do_not_raise():
    d = LandDetector()
    assert d.update(0, True, float("nan"), float("nan"), HOVER)
