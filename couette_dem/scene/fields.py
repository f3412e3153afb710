"""The field helper of the scene's sections and the range checks their fields name.

Each field of :mod:`couette_dem.scene.sections` is made by :func:`_f`: its default and, in its
metadata, its unit, what it means, where its default comes from and its check, a predicate with
the text of what is allowed (applied by :mod:`couette_dem.scene.config`).
"""

from __future__ import annotations

from dataclasses import field

#: Largest time step a scene may name, in Rayleigh times (the stability bench goes this far);
#: beyond :func:`stability.stable_fraction` (measured) a scene must say
#: ``numerics.allow_unmeasured_timestep = true``.
MAX_TIMESTEP_FRACTION = 2.0


def _f(default, unit, doc, source, check=None, types=(float, int), choices=None):
    """Field with metadata: unit, doc, source of the default, a range check or a set of choices."""
    meta = {"unit": unit, "doc": doc, "source": source, "check": check, "types": types, "choices": choices}
    return field(default=default, metadata=meta)


# Range checks: (predicate, text of what is allowed)
POSITIVE = (lambda v: v > 0, "must be > 0")
NON_NEGATIVE = (lambda v: v >= 0, "must be >= 0")
POISSON = (lambda v: -1 < v < 0.5, "must lie in (-1, 0.5)")
RESTITUTION = (lambda v: 0.05 < v <= 1, "must lie in (0.05, 1] (the engine's range)")
FRICTION = (lambda v: 0 <= v <= 10, "must lie in [0, 10]")
FRACTION = (lambda v: 0 < v <= MAX_TIMESTEP_FRACTION, f"must lie in (0, {MAX_TIMESTEP_FRACTION}]")
RANKS = (lambda v: 1 <= v <= 4096, "must be an integer in [1, 4096]")
SEED = (lambda v: 1 <= v < 2**31, "must be an integer in [1, 2^31)")
PRELOAD = (lambda v: 0 <= v <= 0.95, "must lie in [0, 0.95] (a fraction of the expected sliding torque)")
#: The engine's rolling resistance models a scene may name (``grains.rolling_friction``);
#: what each does: :mod:`couette_dem.scene.rolling`.
ROLLING_MODELS = ("off", "cdt", "epsd", "epsd2")
#: mu_r is a lever arm in effective radii: beyond 1 it would reach outside the grains
ROLLING_COEFFICIENT = (lambda v: 0 <= v <= 1, "must lie in [0, 1] (the lever arm mu_r R* within the grains)")
ROLLING_DAMPING = (lambda v: 0 <= v <= 1, "must lie in [0, 1] (a fraction of the critical damping)")
