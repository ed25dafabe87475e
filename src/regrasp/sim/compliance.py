"""An object's ``softness`` as a physical stiffness: Young's modulus, MuJoCo's contact time
constant (Hertz) and the compliance the GelSight feels in series with its gel.

``softness`` (0..1, the object YAML's field) is the modulus on a log scale between rigid
plastic (2 GPa, 0) and a stuffed animal (10 kPa, 1): E = E_rigid (E_soft / E_rigid)^softness.
Moduli from GelSight-lab/TactileEstimateModulus (data/dataset_objects_and_compliance.csv):
plastics 1.7-3.2e9 Pa, rubber toys 6.4e5-8.1e5, erasers 1.9e6-3.4e6, foam 3e5, dry sponge
4.5e5, squishy toys 1.3e4, stuffed animal 1e4; ``softness_of`` converts (``regrasp.sim.catalog``
uses it).

**Contact.** A sphere of the object's smallest half-extent R pressed with F (Hertz) sinks
d = (3 F / (4 E* sqrt R))^(2/3) with stiffness k = 2 E* sqrt(R d), E* = E / (1 - nu^2). The
object of mass m on that spring rings with time constant sqrt(m / k), which is what MuJoCo's
``solref`` time constant is (at damping ratio 1, critical). MuJoCo needs it at least twice the
2 ms timestep, so an object stiffer than about 0.3 MPa (for 100 g and 3 cm; k grows as
E^(2/3)) contacts as rigidly as the integrator allows (4 ms, the value all objects had
before); a plush toy rings at about 13 ms.
"""

from __future__ import annotations

import math

RIGID_MODULUS_PA = 2.0e9  # softness 0: plastics
SOFTEST_MODULUS_PA = 1.0e4  # softness 1: a stuffed animal
POISSON = 0.4  # between foams (0.1-0.3) and rubber (0.5): (1 - nu^2) within 15% of all
REFERENCE_FORCE_N = 10.0  # the grasp force at which the contact is linearised
MIN_TIMECONST_S = 0.004  # twice the default 2 ms timestep: MuJoCo's stiffest stable contact


def young_modulus_pa(softness: float) -> float:
    return RIGID_MODULUS_PA * (SOFTEST_MODULUS_PA / RIGID_MODULUS_PA) ** float(softness)


def softness_of(modulus_pa: float) -> float:
    """The inverse of ``young_modulus_pa``, clipped to [0, 1] and rounded to 3 decimals."""
    s = math.log(RIGID_MODULUS_PA / modulus_pa) / math.log(RIGID_MODULUS_PA / SOFTEST_MODULUS_PA)
    return round(min(max(s, 0.0), 1.0), 3)


def hertz_stiffness_n_m(modulus_pa: float, radius_m: float, force_n: float) -> float:
    """dF/dd of a sphere of radius R on a rigid flat at load F (N/m)."""
    e_star = modulus_pa / (1.0 - POISSON**2)
    depth_m = (3.0 * force_n / (4.0 * e_star * math.sqrt(radius_m))) ** (2.0 / 3.0)
    return 2.0 * e_star * math.sqrt(radius_m * depth_m)


def contact_timeconst_s(softness: float, mass_kg: float, radius_m: float) -> float:
    """MuJoCo's contact time constant for an object (see the module docstring)."""
    k = hertz_stiffness_n_m(young_modulus_pa(softness), radius_m, REFERENCE_FORCE_N)
    return max(MIN_TIMECONST_S, math.sqrt(mass_kg / k))


def gel_series_factor(softness: float, gel_modulus_pa: float) -> float:
    """The fraction of the gel's stiffness left when the object's own compliance is in series
    with it: two layers of the same depth, 1 / k = h / E_gel + h / E_object."""
    e = young_modulus_pa(softness)
    return e / (e + gel_modulus_pa)
