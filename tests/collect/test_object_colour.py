"""Colours drawn per trial (`collect --object-colour random`): the same trials, only the
object's pixels in the front image differ, and a saved state keeps its colour."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from regrasp import fields as F
from regrasp.collect.protocol import CollectConfig, TrialConfig, run_branched_trial, run_trial
from regrasp.errors import ConfigError
from regrasp.sim.objects import COLOUR_LO, COLOUR_SPAN

OWN = CollectConfig(objects="tests", seed=3)
DRAWN = replace(OWN, trial=TrialConfig(object_colour="random"))


def _changed_pixels(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.any(a != b, axis=-1)


@pytest.mark.parametrize("trial_id", [0, 5])
def test_a_drawn_colour_changes_the_front_image_and_nothing_else(world, trial_id):
    own, drawn = run_trial(world, trial_id, OWN), run_trial(world, trial_id, DRAWN)
    assert (drawn.object_name, drawn.success) == (own.object_name, own.success)
    for a, b in zip(own.examples, drawn.examples, strict=True):
        assert set(a) == set(b)
        for key in set(a) - {F.RGB}:
            np.testing.assert_array_equal(np.asarray(a[key]), np.asarray(b[key]), err_msg=key)
        changed = _changed_pixels(a[F.RGB], b[F.RGB])
        assert 0 < changed.mean() < 0.25  # the object, not the table, gripper or background
    again = run_trial(world, trial_id, DRAWN)  # a function of (seed, trial): resumable
    np.testing.assert_array_equal(again.examples[0][F.RGB], drawn.examples[0][F.RGB])


def test_trials_draw_their_own_colours_in_the_documented_range(world):
    seen = []
    for trial_id in range(3):
        run_trial(world, trial_id, DRAWN)
        rgba = world.object_colour()
        assert np.all(rgba == rgba[0])  # one colour for every geom of the object
        assert rgba[0, 3] == 1.0
        assert np.all((COLOUR_LO <= rgba[0, :3]) & (rgba[0, :3] <= COLOUR_LO + COLOUR_SPAN))
        seen.append(tuple(rgba[0]))
    assert len(set(seen)) == 3


def test_every_branch_of_a_state_keeps_its_drawn_colour(world):
    """Branches restore the saved state; their hold images (after each branch's regrasp) show
    the drawn colour, not the object's own."""
    own = run_branched_trial(world, 2, OWN, 3)
    drawn = run_branched_trial(world, 2, DRAWN, 3)
    for a, b in zip(own, drawn, strict=True):
        assert a.success == b.success
        hold_own, hold_drawn = a.examples[1], b.examples[1]
        np.testing.assert_array_equal(hold_own[F.TACTILE["left"]], hold_drawn[F.TACTILE["left"]])
        assert _changed_pixels(hold_own[F.RGB], hold_drawn[F.RGB]).any()


def test_a_saved_state_restores_its_colour_even_after_another_object(world):
    world.reset("cup")
    world.set_object_colour((0.9, 0.1, 0.1, 1.0))
    state = world.get_state()
    world.set_object_colour((0.1, 0.1, 0.9, 1.0))
    world.reset_to(state)  # the same model: only the colour is put back
    np.testing.assert_allclose(world.object_colour()[0, :3], [0.9, 0.1, 0.1], rtol=1e-6)
    world.reset("ball")
    world.reset_to(state)  # the cup's model rebuilt in its own colour, then the saved one
    np.testing.assert_allclose(world.object_colour()[0, :3], [0.9, 0.1, 0.1], rtol=1e-6)


def test_the_default_keeps_older_metadata_and_a_bad_value_is_refused():
    assert "object_colour" not in OWN.to_dict()["trial"]
    assert DRAWN.to_dict()["trial"]["object_colour"] == "random"
    with pytest.raises(ConfigError, match="object_colour"):
        TrialConfig(object_colour="blue")
