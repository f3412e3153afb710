"""Presets of ``numerics.preset``: the grains' stiffness and the time step, chosen together.

A preset fills in the scene keys it names unless the scene gives them itself (an explicit key
always wins). Their cost and error, measured against ``reference`` by
``couette-dem bench speed-error``, are in the README ("Run time against error").

- ``reference``: grains of 100 MPa, a tenth of a Rayleigh time per step; the stiffest and
  finest the benchmark affords, the standard the others are measured against.
- ``balanced``: 10 MPa, a fifth of a Rayleigh time (the demo's settings).
- ``fast``: 3 MPa (below the engine's 5 MPa floor: ``soft_particles``), 0.35 Rayleigh times
  (measured stable to 0.8 at this stiffness): 20x fewer steps per simulated second than
  ``reference``.

This module imports no other of the package (the config imports it).
"""

from __future__ import annotations

#: {preset: {(section, key): value}}
PRESETS: dict[str, dict[tuple[str, str], object]] = {
    "reference": {("grains", "youngs_modulus"): 1.0e8, ("numerics", "timestep_fraction"): 0.1},
    "balanced": {("grains", "youngs_modulus"): 1.0e7, ("numerics", "timestep_fraction"): 0.2},
    "fast": {
        ("grains", "youngs_modulus"): 3.0e6,
        ("numerics", "timestep_fraction"): 0.35,
        ("numerics", "soft_particles"): True,
    },
}

#: The value of ``numerics.preset`` that sets nothing.
NO_PRESET = "none"


def apply_preset(data: dict) -> dict:
    """A copy of the scene dict ``data`` with its preset's keys filled in where it gives none.

    The preset's name must already be valid (one of :data:`PRESETS` or :data:`NO_PRESET`);
    anything else (a name of another type, a ``numerics`` that is no table) is returned
    unchanged for the scene check to refuse.
    """
    numerics = data.get("numerics")
    name = numerics.get("preset", NO_PRESET) if isinstance(numerics, dict) else NO_PRESET
    if not isinstance(name, str) or name not in PRESETS:
        return data
    out = {sec: dict(keys) if isinstance(keys, dict) else keys for sec, keys in data.items()}
    for (section, key), value in PRESETS[name].items():
        sec = out.setdefault(section, {})
        if isinstance(sec, dict):
            sec.setdefault(key, value)
    return out
