"""The GelSight pictures people look at: a contact's change is visible, a still gel is black."""

from __future__ import annotations

import numpy as np

from regrasp.sim.montage import CHANGE_LABEL, DISPLAY_GAIN, state_tiles, tactile_change


def test_a_contacts_few_grey_levels_show_bright_and_no_change_is_black():
    background = np.full((8, 8, 3), 120, np.uint8)
    pressed = background.copy()
    pressed[2:6, 2:6] += 16  # a hold's typical change: 8-25 grey levels
    shown = tactile_change(pressed, background)
    assert shown[3, 3].min() >= 128  # at least half white
    assert shown[0, 0].max() == 0 and tactile_change(background, background).max() == 0
    assert tactile_change(pressed + 100, background).max() == 255  # clipped, not wrapped
    assert str(f"x{DISPLAY_GAIN:g}") in CHANGE_LABEL


def test_the_tiles_say_their_gain():
    state = {
        "rgb": np.zeros((4, 4, 3), np.uint8),
        **{f"tactile_{s}": np.zeros((4, 4, 3), np.uint8) for s in ("left", "right")},
        **{f"tactile_{s}_background": np.zeros((4, 4, 3), np.uint8) for s in ("left", "right")},
    }
    labels = [label for _, label in state_tiles(state)]
    assert labels[1:] == [f"GelSight {s}, change x{DISPLAY_GAIN:g}" for s in ("left", "right")]
