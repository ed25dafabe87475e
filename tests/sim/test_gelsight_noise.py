"""The GelSight's measured noise and the replaced gels' lighting (regrasp.sim.gelsight_noise)."""

from __future__ import annotations

import numpy as np
import pytest

from regrasp.collect.labels import contact_fraction
from regrasp.collect.protocol import CollectConfig, TrialConfig, run_trial
from regrasp.errors import CommandError, ConfigError
from regrasp.sim.config import GelSightConfig
from regrasp.sim.gelsight import GelSight
from regrasp.sim.gelsight_noise import MEASURED, gel_lighting_dn, measure_noise


@pytest.mark.parametrize("calibration", sorted(MEASURED))
def test_the_figures_are_the_calibration_frames_measurements(calibration):
    got, quoted = measure_noise(calibration), MEASURED[calibration]
    for name in ("pixel_dn", "frame_offset_dn", "lighting_rms_dn"):
        np.testing.assert_allclose(getattr(got, name), getattr(quoted, name), atol=0.006)
    assert got.lighting_sigma_px == pytest.approx(quoted.lighting_sigma_px, abs=0.006)


def test_frames_of_the_untouched_gel_differ_by_the_measured_noise():
    sensor, fig = GelSight(GelSightConfig()), MEASURED["gelsight"]
    frames = np.stack([sensor.no_contact_frame(np.random.default_rng(i)) for i in range(40)])
    diff = frames.astype(float) - sensor._background_dn  # Taxim's unrounded image
    offsets = diff.mean(axis=(1, 2))  # per frame and channel
    np.testing.assert_allclose(offsets.std(axis=0), fig.frame_offset_dn, rtol=0.35, atol=0.15)
    pixel = (diff - offsets[:, None, None, :]).std(axis=(0, 1, 2))
    # 8-bit rounding adds 1/12 DN^2 to the variance
    np.testing.assert_allclose(pixel, np.sqrt(np.square(fig.pixel_dn) + 1 / 12), rtol=0.05)
    np.testing.assert_array_equal(sensor.no_contact_frame(np.random.default_rng(3)), frames[3])


def test_noise_off_gives_tax_ims_clean_image():
    clean = GelSight(GelSightConfig(noise=False))
    a = clean.no_contact_frame(np.random.default_rng(0))
    np.testing.assert_array_equal(a, clean.no_contact_frame(np.random.default_rng(1)))


def test_replaced_gels_light_differently_within_the_measured_range():
    fig = MEASURED["gelsight"]
    assert not gel_lighting_dn("gelsight", 120, 160, 0, 0).any()  # the calibrated gel
    g1, g2, right = (
        gel_lighting_dn("gelsight", 120, 160, side, gel) for side, gel in ((0, 1), (0, 2), (1, 1))
    )
    np.testing.assert_allclose(g1.std(axis=(0, 1)), fig.lighting_rms_dn, rtol=1e-4)
    np.testing.assert_allclose(g1.mean(axis=(0, 1)), 0.0, atol=1e-4)
    assert abs(np.corrcoef(g1.ravel(), g2.ravel())[0, 1]) < 0.3
    assert abs(np.corrcoef(g1.ravel(), right.ravel())[0, 1]) < 0.3
    # smooth: neighbouring pixels nearly equal, as the measured correlation length says
    assert np.corrcoef(g1[:, :-1].ravel(), g1[:, 1:].ravel())[0, 1] > 0.95
    sensor = GelSight(GelSightConfig(noise=False))
    worn = sensor.no_contact_frame(gel=1).astype(float) - sensor.no_contact_frame().astype(float)
    assert np.abs(worn - g1).max() <= 1.0 + 1e-6  # the field itself, up to two roundings


def test_the_label_detector_sees_no_contact_in_noise_alone():
    sensor = GelSight(GelSightConfig())
    for i in range(30):
        a = sensor.no_contact_frame(np.random.default_rng(2 * i), gel=i % 3)
        b = sensor.no_contact_frame(np.random.default_rng(2 * i + 1), gel=i % 3)
        assert contact_fraction(a, b) == 0.0


def test_trials_wear_the_gels_in_turn(world):
    cfg = CollectConfig(seed=5, trial=TrialConfig(gels=3))
    result = run_trial(world, 4, cfg)
    assert {e["gel"] for e in result.examples} == {1}
    assert world.gel == 1
    world.set_gel(0)
    with pytest.raises(ConfigError, match="gels"):
        TrialConfig(gels=0)
    with pytest.raises(CommandError, match="gel must be"):
        world.set_gel(-1)


def test_replay_restores_the_gel_and_the_same_frames(world):
    world.reset("cup")
    world.set_gel(2)
    world.move_to([0.0, 0.0, 0.05, 0.0])
    world.close(10.0)
    state = world.get_state()
    image = world.tactile_image("left")  # a restore is the straight run (test_branching.py)
    world.set_gel(0)
    world.move_to([0.0, 0.0, 0.08, 0.0])
    world.reset_to(state)
    assert world.gel == 2
    np.testing.assert_array_equal(world.tactile_image("left"), image)
    world.set_gel(0)
