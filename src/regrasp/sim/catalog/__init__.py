"""Where the object sets come from: the household training objects at published sizes and
masses (``household``), the built-in sets' generator (``sets``) and the rule-book objects no
one tuned for (``rulebook``). ``python -m regrasp.sim.catalog`` (``make objects``) rewrites
them all, byte for byte the same."""
