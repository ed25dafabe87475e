"""Labels from touch: is the object still in contact with the gel after the lift?

The paper labelled its trials with a classifier on the GelSight images. Simulated GelSight
images are noise-free (no contact renders exactly the background), so a threshold detector on
the difference to the pre-contact frame is enough: some pixels must change visibly.
"""

from __future__ import annotations

import numpy as np

from regrasp.fields import tactile_difference

PIXEL_CHANGE = 12  # summed over R, G and B (0-765): well above rounding, below faint contact
MIN_AREA_FRACTION = 0.005  # 0.5% of the imaged gel, about 1.3 mm^2


def contact_fraction(image: np.ndarray, background: np.ndarray) -> float:
    """Fraction of pixels that differ visibly from the pre-contact frame."""
    diff = np.abs(tactile_difference(image, background)).sum(axis=-1)
    return float((diff > PIXEL_CHANGE).mean())


def tactile_contact(image: np.ndarray, background: np.ndarray) -> bool:
    """True when the gel shows a contact patch."""
    return contact_fraction(image, background) >= MIN_AREA_FRACTION
