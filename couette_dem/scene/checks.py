"""The checks of a scene's derived numbers, made on the numbers of its plan.

:func:`couette_dem.scene.plan.make_plan` computes the time step, the spring period, the plate's
moment of inertia and the expected sliding torque once, and passes them to :func:`check_numbers`
before it builds any geometry from them (after :func:`check_size` and :func:`check_steps`, made
on estimates first, so that no count overflows or takes long); the range of inertia its bead layer
allows is checked once the layer is built (:func:`check_inertia`). The checks
that need no derived number are :func:`couette_dem.scene.config.check_scene`, run first. Every
error is a :class:`~couette_dem.common.errors.ConfigError` naming the field (``section.key``),
its value and what is allowed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from couette_dem import geometry
from couette_dem.common.errors import ConfigError
from couette_dem.scene import derived, stability, time_steps
from couette_dem.scene.fields import MAX_TIMESTEP_FRACTION
from couette_dem.scene.sections import SECTIONS, Scene

#: Most beads of a layer built at random (the plate's, the rough floor): the plan builds them by
#: random sequential addition before anything runs, in a time that grows faster than the count
#: (measured ~16 s for 45,000 beads on a loaded 2-core machine; the paper's cell has 12,500).
MAX_LAYER_BEADS = 100_000

#: Most atoms (plate beads, floor grains, free grains) of a scene: the plan holds every one in
#: memory before anything runs (assumption: twenty times the paper's cell, 5.1e5 atoms).
MAX_ATOMS = 10_000_000

#: Most time steps of a stage or an interval: LIGGGHTS 3.8 takes at most 2^31 - 1 in one
#: command ('run N', src/run.cpp: "Invalid run command N value"), dump and restart intervals alike.
MAX_STEPS = 2**31 - 1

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
            f"{inertia * (2 * math.pi / (steps * timestep)) * (2 * math.pi / (steps * timestep)):.4g} N m/rad",
        )
    if scene.cell.fill_height > 0 and expected_torque / d.spring_constant > MAX_EXPECTED_DEFLECTION:
        raise ConfigError(
            "drive.spring_constant",
            d.spring_constant,
            f"the expected sliding torque ~{expected_torque:.3g} N m would deflect the spring by "
            f"more than pi/2 (the deflection is measured modulo 2 pi): kappa >= "
            f"{expected_torque / MAX_EXPECTED_DEFLECTION:.3g} N m/rad",
        )


def check_inertia(scene: Scene, inertia: float, bounds: tuple[float, float]) -> None:
    """Refuse a plate moment of ``inertia`` (kg m2) outside the open range ``bounds`` (kg m2) its
    bead layer can take at the plate's mass (made once the layer is built, after the other checks)."""
    lo, hi = bounds
    if not lo < inertia < hi:
        raise ConfigError(
            "plate.moment_of_inertia",
            inertia,
            f"a plate of mass {scene.plate.mass:g} kg made of this bead layer can only have "
            f"{lo:.4g} < I < {hi:.4g} kg m2 (all mass at the innermost / outermost beads)",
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


def _value(scene: Scene, key: str) -> float:
    section, name = key.split(".")
    return getattr(getattr(scene, section), name)


def _deviation(scene: Scene, key: str, grows: bool) -> float:
    """How far the scene's ``key`` lies from its default, in the direction that makes more atoms."""
    section, name = key.split(".")
    default = getattr(SECTIONS[section](), name)
    value = _value(scene, key)
    return value / default if grows else default / value


def check_size(scene: Scene) -> None:
    """Refuse a scene of more atoms than the plan can build (:data:`MAX_LAYER_BEADS` in a random
    layer, :data:`MAX_ATOMS` in all), from estimates made before any geometry is built. The
    field named is the one of the sizes at fault that lies farthest from its default."""
    c, g, p = scene.cell, scene.grains, scene.plate
    channel = f"between cell.inner_radius = {c.inner_radius:g} m and cell.outer_radius = {c.outer_radius:g} m"
    plate = derived.layer_beads(
        c.inner_radius + p.radial_clearance, c.outer_radius - p.radial_clearance, p.bead_diameter
    )
    if plate > MAX_LAYER_BEADS:
        what = (
            f"the plate's bead layer {channel} holds ~{plate:.3g} beads of plate.bead_diameter = {p.bead_diameter:g} m"
        )
        _too_many(scene, what, MAX_LAYER_BEADS, ["plate.bead_diameter"])
    grains = derived.grain_estimate(scene)
    floor = derived.layer_beads(c.inner_radius, c.outer_radius, g.diameter) if c.rough_bottom and grains else 0.0
    if floor > MAX_LAYER_BEADS:
        what = f"the rough floor {channel} holds ~{floor:.3g} grains of grains.diameter = {g.diameter:g} m"
        _too_many(scene, what, MAX_LAYER_BEADS, ["grains.diameter"])
    if plate + floor + grains > MAX_ATOMS:
        what = (
            f"the bed {channel}, cell.fill_height = {c.fill_height:g} m deep, holds ~{grains:.3g} grains of "
            f"grains.diameter = {g.diameter:g} m"
        )
        _too_many(scene, what, MAX_ATOMS, ["grains.diameter"], ["cell.fill_height"])


def _too_many(scene: Scene, what: str, limit: int, smaller: list[str], larger: tuple | list = ()) -> None:
    """Refuse ``what``, naming the key of ``smaller`` (more atoms when smaller), ``larger`` or
    ``cell.outer_radius`` (more when larger) that lies farthest from its default."""
    grows = {key: False for key in smaller} | {key: True for key in ["cell.outer_radius", *larger]}
    key = max(grows, key=lambda k: _deviation(scene, k, grows[k]))
    raise ConfigError(
        key,
        _value(scene, key),
        f"{what}, beyond the {limit:,} the plan builds in memory before any run; allowed: a narrower or "
        "shallower channel, or larger grains or beads",
    )


def check_steps(scene: Scene) -> None:
    """Refuse a stage or an interval of more than :data:`MAX_STEPS` time steps, first from the
    times over the step as floats (so that no step count overflows while it is computed), then
    from the plan's own whole step counts; a step that rounds to 0 s is refused too."""
    r, pre, out, n = scene.run, scene.prepare, scene.output, scene.numerics
    base, interval = time_steps.base_timestep(scene), 1.0 / r.sample_rate
    _refuse_steps(scene, {"run.sample_rate": interval / base if base > 0 else math.inf}, base)
    dt = time_steps.timestep(scene)
    times = {
        "run.settle_time": r.settle_time / time_steps.SETTLE_CHECKS,
        "run.lay_time": r.lay_time / time_steps.SETTLE_CHECKS,
        "run.spinup_time": r.spinup_time,
        "run.measure_time": r.spinup_time + max(r.measure_time, interval),
        "prepare.chunk_time": pre.chunk_time,
        "prepare.preshear_time": pre.preshear_time + pre.chunk_time,
        "run.restart_interval": r.restart_interval or r.measure_time / 10,
        "output.particles_every": out.particles_every or 0.0,
        "output.contacts_every": out.contacts_every or 0.0,
        "numerics.monitor_interval": n.monitor_interval,
    }
    _refuse_steps(scene, {key: t / dt for key, t in times.items()}, dt)
    steps = time_steps.stage_steps(scene)
    exact = {
        "run.settle_time": time_steps.settle_chunk(scene),
        "run.lay_time": time_steps.lay_chunk(scene),
        "run.measure_time": steps["spinup"] + steps["measure"],
        "prepare.preshear_time": steps["preshear"],
        "run.restart_interval": time_steps.restart_every(scene),
    }
    _refuse_steps(scene, exact, dt)


def _refuse_steps(scene: Scene, steps: Mapping[str, float], timestep: float) -> None:
    for key, count in steps.items():
        if count <= MAX_STEPS:
            continue
        value = _value(scene, key)
        if key == "run.sample_rate":
            allowed = f"run.sample_rate >= {1 / (MAX_STEPS * timestep):.4g} Hz" if timestep > 0 else "a time step > 0"
        else:
            allowed = f"{key} <= {MAX_STEPS * timestep:.4g} s at this time step, or a larger time step"
        raise ConfigError(
            key,
            value,
            f"it takes {count:.4g} time steps of {timestep:.4g} s, beyond the {MAX_STEPS} (2^31 - 1) the engine "
            f"takes in one command (LIGGGHTS 'run N'); allowed: {allowed}",
        )
