"""Rolling resistance of the grains: the engine's ``rolling_friction`` models a scene may name.

Smooth spheres resist sliding (Coulomb friction, ``grains.friction``) but not rolling: two
grains in contact roll over each other for free. Real beads are not perfect spheres and their
contacts are patches, not points, so a rolling grain meets a torque. LIGGGHTS 3.8 adds it to
``pair_style gran`` and ``fix wall/gran`` with the keyword ``rolling_friction MODEL`` (manual:
``gran_rolling_friction_*``; source: ``src/rolling_model_*.h`` of LIGGGHTS-PUBLIC). Each model
reads the coefficient of rolling friction mu_r per type pair (``fix property/global
coefficientRollingFriction peratomtypepair``): dimensionless, the lever arm of the largest
rolling torque as a fraction of the effective radius R* = R_i R_j / (R_i + R_j) (a wall
contact: R* = R_i). w_r = w_i - w_j is the relative angular velocity, its part along the
contact normal (torsion) removed (the engine's default, ``torsionTorque off``).

``grains.rolling_friction`` (``grains.rolling_friction_coefficient`` = mu_r):

``off`` (the default)
    No rolling torque; the deck is the one written before rolling resistance existed.
``cdt`` (constant directional torque; Ai et al., Powder Technol. 206, 269, 2011)
    A torque of constant magnitude mu_r k_n delta_n R* (mu_r times the elastic normal force
    times R*) against w_r, whenever w_r is not zero. No memory, no stiffness: a grain at rest
    in a heap meets no torque until it turns, and the torque's direction flips with that of a
    slight rocking, which makes the model chatter in static packings.
``epsd2`` (elastic-plastic spring; Iwashita and Oda)
    A rolling spring: the torque grows by k_r w_r dt each step, k_r = k_t R*^2 (k_t the
    tangential stiffness of the Hertz contact), and is capped at mu_r |F_n| R* (full
    mobilisation, then it slides in rolling as Coulomb friction does in sliding). Kept in the
    contact history (which needs ``tangential history``, the deck's), no damper: a grain at
    rest keeps the torque its last turn wound up.
``epsd`` (elastic-plastic spring-dashpot; Ai et al.)
    The same spring with k_r = 2.25 k_n mu_r^2 R*^2 and the same cap, plus, below the cap, a
    viscous torque eta_r 2 sqrt(I_r k_r) w_r (``coefficientRollingViscousDamping`` eta_r =
    ``grains.rolling_viscous_damping``: a fraction of the critical damping of the rolling
    spring, I_r the pair's reduced moment of inertia). The cap does not limit the damper: while
    the (soft) spring winds up, a fast rotation is braked harder than the cap allows (a grain
    set rolling at 20 rad/s on the floor with mu_r = 0.05 and eta_r = 0.3 stops 8 % sooner than
    the cap alone stops it, ``tests/test_rolling.py``); without the damper the stopped grain
    rocks on its soft spring.

``epsd3`` (``epsd`` with a user's stiffness prefactor, a further global property) is not
offered. This engine build has ``cdt`` among its optimised contact models, not ``epsd`` or
``epsd2`` (it warns that they run up to 20 % slower). The same model and coefficient hold for
every type pair: grain-grain, grain-plate bead, grain-floor grain and grain-wall (the wall fixes
take the model as the pair style does).

A model needs its coefficient and a coefficient its model (:func:`check_rolling` refuses
either alone, and the damper without ``epsd``), so that no key of a scene is silently unused.
Rolling resistance is part of the contact model the bed is poured with: it enters the bed's
key (:func:`couette_dem.beds.store.bed_inputs`), and only when a model is on, so that the beds
of smooth grains keep their keys.
"""

from __future__ import annotations

from couette_dem.common.errors import ConfigError
from couette_dem.scene.apparatus import Grains

#: the grains' keys of rolling resistance (left out of the bed key while the model is 'off')
ROLLING_KEYS = ("rolling_friction", "rolling_friction_coefficient", "rolling_viscous_damping")

#: models that read the rolling damper ``coefficientRollingViscousDamping``
DAMPED_MODELS = ("epsd",)


def rolling_on(grains: Grains) -> bool:
    """Whether the grains resist rolling (a model other than 'off')."""
    return grains.rolling_friction != "off"


def check_rolling(grains: Grains) -> None:
    """Refuse a rolling model without its coefficient, a coefficient without a model, and a
    rolling damper without a model that reads it (:class:`ConfigError` naming the key)."""
    model, mu_r, eta_r = grains.rolling_friction, grains.rolling_friction_coefficient, grains.rolling_viscous_damping
    if model == "off":
        if mu_r is not None:
            raise ConfigError(
                "grains.rolling_friction_coefficient",
                mu_r,
                "is read only with a rolling model: set grains.rolling_friction to 'cdt', 'epsd' or "
                "'epsd2', or leave the coefficient out",
            )
    elif mu_r is None:
        raise ConfigError(
            "grains.rolling_friction",
            model,
            "needs grains.rolling_friction_coefficient (mu_r in [0, 1]; DEM values for glass beads "
            "are of order 0.001-0.1)",
        )
    if model in DAMPED_MODELS and eta_r is None:
        raise ConfigError(
            "grains.rolling_friction",
            model,
            "needs grains.rolling_viscous_damping (eta_r in [0, 1], a fraction of the critical damping)",
        )
    if model not in DAMPED_MODELS and eta_r is not None:
        raise ConfigError(
            "grains.rolling_viscous_damping",
            eta_r,
            f"is read only with grains.rolling_friction = 'epsd' (not '{model}'): leave it out",
        )


def bed_rolling(grains: Grains) -> dict:
    """The rolling keys a bed depends on: none while the model is 'off' (the keys of beds of
    smooth grains unchanged), else every key of :data:`ROLLING_KEYS` that is set."""
    if not rolling_on(grains):
        return {}
    return {k: getattr(grains, k) for k in ROLLING_KEYS if getattr(grains, k) is not None}
