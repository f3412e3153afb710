"""The checks of a scene's derived numbers, made on the numbers of its plan.

:func:`couette_dem.scene.plan.make_plan` computes the time step, the spring period, the plate's
moment of inertia (and the range its bead layer allows) and the expected sliding torque once,
and passes them to :func:`check_numbers` before it builds any geometry from them. The checks
that need no derived number are :func:`couette_dem.scene.config.check_scene`, run first. Every
error is a :class:`~couette_dem.common.errors.ConfigError` naming the field (``section.key``),
its value and what is allowed.
"""

from __future__ import annotations

import math

from couette_dem import geometry
from couette_dem.common.errors import ConfigError
from couette_dem.scene import stability
from couette_dem.scene.fields import MAX_TIMESTEP_FRACTION
from couette_dem.scene.sections import Scene

#: Fewest time steps per period of the free plate on its spring.
MIN_STEPS_PER_SPRING_PERIOD = 50

#: Largest spring deflection (rad) of the expected sliding torque: the deflection is measured
#: modulo 2 pi.
MAX_EXPECTED_DEFLECTION = 0.5 * math.pi


def check_numbers(
    scene: Scene,
    *,
    rayleigh_time: float,
    base_timestep: float,
    timestep: float,
    spring_period: float,
    inertia: float,
    inertia_bounds: tuple[float, float],
    expected_torque: float,
) -> None:
    """Check the derived numbers of ``scene``; raises :class:`ConfigError` on the first problem.

    Parameters
    ----------
    scene : Scene
        The scene, already through :func:`couette_dem.scene.config.check_scene`.
    rayleigh_time : float
        Rayleigh time of the smallest grain, s.
    base_timestep : float
        Time step asked for before rounding to whole steps per sample, s.
    timestep : float
        The engine's time step, s.
    spring_period : float
        Period of the free plate on its spring, s.
    inertia : float
        Plate moment of inertia about the axis, kg m2.
    inertia_bounds : tuple of float
        Open range (kg m2) of the moments of inertia the plate's bead layer can take.
    expected_torque : float
        Rough sliding torque of the bed, N m.

    Also refuses a step the drive makes too coarse (:func:`check_drive_step`) and a rim clearance
    that wedges grains (:func:`check_rim_clearance`).
    """
    _check_stable_timestep(scene, rayleigh_time, base_timestep)
    check_drive_step(scene, rayleigh_time, base_timestep)
    check_rim_clearance(scene)
    r, d = scene.run, scene.drive
    if r.sample_rate > 1.0 / base_timestep:
        raise ConfigError(
            "run.sample_rate",
            r.sample_rate,
            f"must not exceed 1/timestep = {1.0 / base_timestep:.6g} Hz",
        )
    steps = MIN_STEPS_PER_SPRING_PERIOD
    if spring_period < steps * timestep:
        raise ConfigError(
            "drive.spring_constant",
            d.spring_constant,
            f"the spring period 2 pi sqrt(I/kappa) = {spring_period:.3g} s must span at least {steps} "
            f"time steps ({steps * timestep:.3g} s): kappa <= "
            f"{inertia * (2 * math.pi / (steps * timestep)) ** 2:.4g} N m/rad",
        )
    lo, hi = inertia_bounds
    if not lo < inertia < hi:
        raise ConfigError(
            "plate.moment_of_inertia",
            inertia,
            f"a plate of mass {scene.plate.mass:g} kg made of this bead layer can only have "
            f"{lo:.4g} < I < {hi:.4g} kg m2 (all mass at the innermost / outermost beads)",
        )
    if scene.cell.fill_height > 0 and expected_torque / d.spring_constant > MAX_EXPECTED_DEFLECTION:
        raise ConfigError(
            "drive.spring_constant",
            d.spring_constant,
            f"the expected sliding torque ~{expected_torque:.3g} N m would deflect the spring by "
            f"more than pi/2 (the deflection is measured modulo 2 pi): kappa >= "
            f"{expected_torque / MAX_EXPECTED_DEFLECTION:.3g} N m/rad",
        )


def _check_stable_timestep(scene: Scene, rayleigh_time: float, base_timestep: float) -> None:
    """A step beyond the measured stable region (or the largest a scene may name) is refused."""
    c, n = scene.cell, scene.numerics
    if c.fill_height <= 0:
        return
    dt_r = rayleigh_time
    key, value = (
        ("numerics.timestep", n.timestep)
        if n.timestep is not None
        else ("numerics.timestep_fraction", n.timestep_fraction)
    )
    fraction = base_timestep / dt_r
    if fraction > MAX_TIMESTEP_FRACTION:
        raise ConfigError(
            key,
            value,
            f"must not exceed {MAX_TIMESTEP_FRACTION} Rayleigh times = "
            f"{MAX_TIMESTEP_FRACTION * dt_r:.4g} s for these grains (Rayleigh time {dt_r:.4g} s)",
        )
    limit = stability.stable_fraction(scene.grains.youngs_modulus)
    if fraction > limit and not n.allow_unmeasured_timestep:
        raise ConfigError(
            key,
            value,
            f"the step is {fraction:.3g} Rayleigh times, beyond the {limit} measured "
            f"stable (docs/performance.md, 'Numerical stability'); allowed: <= {limit * dt_r:.4g} s for "
            "these grains, or numerics.allow_unmeasured_timestep = true",
        )


def check_neighbour_lists(scene: Scene, limits: stability.Limits, skin: float) -> None:
    """Refuse neighbour-list settings under which a rebuild could miss a crossing.

    The list is checked every ``numerics.neighbor_every`` steps (the engine's 1 by default) and
    rebuilt once a grain has moved half the skin: a grain moving at the stability monitor's speed
    bound (the plan's ``limits.max_rms_speed``, m/s; faster is stopped as unstable) must not
    travel more than ``skin / 2`` (m) in ``every x limits.timestep`` (s). Also refuses an
    ``atom_modify sort`` bin size without its ``sort_every``. Made when ``neighbor_every`` or
    ``neighbor_check`` is set: scenes that set neither keep the engine's settings unchecked.
    """
    n = scene.numerics
    if n.sort_binsize is not None and n.sort_every is None:
        raise ConfigError(
            "numerics.sort_binsize", n.sort_binsize, "needs numerics.sort_every (atom_modify sort takes both)"
        )
    if scene.cell.fill_height <= 0 or (n.neighbor_every is None and n.neighbor_check is None):
        return  # unset, the engine's own settings, accepted as before
    every = n.neighbor_every if n.neighbor_every is not None else 1
    speed_bound, timestep = limits.max_rms_speed, limits.timestep
    travel = speed_bound * every * timestep
    if travel > 0.5 * skin:
        largest = math.floor(0.5 * skin / (speed_bound * timestep))
        fewer = f"numerics.neighbor_every <= {largest} at this skin, or " if largest >= 1 else ""
        key, value = (
            ("numerics.neighbor_every", every) if n.neighbor_every is not None else ("numerics.neighbor_skin", skin)
        )
        raise ConfigError(
            key,
            value,
            f"a grain at the monitor's speed bound {speed_bound:.3g} m/s travels {travel:.3g} m between "
            f"neighbour-list checks ({every} x {timestep:.3g} s), more than half the skin "
            f"({0.5 * skin:.3g} m): allowed {fewer}numerics.neighbor_skin >= {2 * travel:.3g} m",
        )


def rim_wedge(scene: Scene) -> geometry.RimWedge:
    """The rim clearances of ``scene`` (:func:`couette_dem.geometry.rim_wedge`), its grains
    squeezed by the stability monitor's largest accepted overlap (``numerics.max_overlap`` x the
    smallest grain): a grain can be squeezed that far before the run counts as unstable."""
    g, p = scene.grains, scene.plate
    squeeze = scene.numerics.max_overlap * g.diameter * (1 - g.polydispersity)
    return geometry.rim_wedge(p.bead_diameter, g.diameter, g.polydispersity, g.friction, g.wall_friction, squeeze)


def check_rim_clearance(scene: Scene) -> None:
    """Refuse a ``plate.radial_clearance`` at which a free grain can be wedged between a rim bead
    and the inner or outer wall (:mod:`couette_dem.geometry.wedge`), unless
    ``numerics.allow_rim_wedge``. Scenes without grains are not checked."""
    if scene.cell.fill_height <= 0 or scene.numerics.allow_rim_wedge:
        return
    clearance = scene.plate.radial_clearance
    rule = rim_wedge(scene)
    if rule.wedges(clearance):
        (unsafe,) = rule.unsafe
        raise ConfigError(
            "plate.radial_clearance",
            clearance,
            f"{unsafe.reason.replace('the wall', 'the inner (or outer) wall')}, for clearances "
            f"{unsafe.low * 1e3:.3g} <= c < {unsafe.high * 1e3:.4g} mm; allowed: {rule.allowed()} "
            "(couette_dem.geometry.wedge), or numerics.allow_rim_wedge = true",
        )


def check_drive_step(scene: Scene, rayleigh_time: float, base_timestep: float) -> None:
    """Refuse a step that the drive makes too coarse: the plate's edge, at ``drive.omega`` (or the
    pre-shear's faster ``prepare.omega``) x ``cell.outer_radius``, hits a grain at rest; that Hertz
    contact (:func:`stability.hertz_time` of the smallest grain) must span at least
    1 / :data:`stability.MAX_HERTZ_FRACTION` steps (beyond, the step is outside the measured stable
    region: ``numerics.allow_unmeasured_timestep`` accepts it). Scenes without grains are not checked."""
    c, g, n = scene.cell, scene.grains, scene.numerics
    if c.fill_height <= 0 or n.allow_unmeasured_timestep:
        return
    omega = max(abs(scene.drive.omega), abs(scene.prepare.omega or 0.0))
    speed = omega * c.outer_radius
    d_min = g.diameter * (1 - g.polydispersity)
    t_hertz = stability.hertz_time(d_min, g.density, g.youngs_modulus, g.poisson_ratio, speed)
    limit = stability.MAX_HERTZ_FRACTION * t_hertz
    if base_timestep <= limit:
        return
    key, value = (
        ("numerics.timestep", n.timestep)
        if n.timestep is not None
        else ("numerics.timestep_fraction", n.timestep_fraction)
    )
    fastest = omega * (limit / base_timestep) ** 5  # t_hertz ~ speed^-1/5
    raise ConfigError(
        key,
        value,
        f"the plate's edge moves at {speed:.3g} m/s (omega {omega:g} rad/s at r = {c.outer_radius:g} m): a grain it "
        f"hits is in contact for a Hertz time of {t_hertz:.3g} s, and the step {base_timestep:.3g} s exceeds "
        f"{stability.MAX_HERTZ_FRACTION:g} of it; allowed: a step <= {limit:.4g} s "
        f"({limit / rayleigh_time:.3g} Rayleigh times), or a drive of omega <= {fastest:.3g} rad/s, or "
        "numerics.allow_unmeasured_timestep = true",
    )
