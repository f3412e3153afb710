"""Broken sweep files, generated: a hypothesis strategy that makes them from the shipped ones.

Each is a shipped sweep file (:data:`SWEEP_FILES`) changed once: its ``base`` (missing, a
folder, the sweep itself, a chain of sweeps), the base scene (changed as
:func:`couette_dem.bench.bad_scenes.scene_dicts` changes a scene), an axis or its key, a table
or a key, a sweep of many runs, or its TOML text broken; :mod:`couette_dem.bench.bad_input`
judges them.

Needs the test extras (hypothesis, tomli-w); nothing else of the package imports this module.
"""

from __future__ import annotations

import copy
from pathlib import Path

from hypothesis import strategies as st

from couette_dem.bench.bad_scenes import (
    DOTTED,
    ROOT,
    SCENES,
    Case,
    broken_text,
    misspell,
    read_toml,
    scene_dicts,
    toml_bytes,
    values,
)

#: the shipped sweep files mutated
SWEEP_FILES = sorted((ROOT / "scripts" / "studies").glob("*.toml"))
SWEEPS = {p.stem: read_toml(p) for p in SWEEP_FILES}


@st.composite
def sweep_cases(draw) -> Case:
    """A sweep file of one change: its base, an axis, a table or key, or its TOML text."""
    name = draw(st.sampled_from(sorted(SWEEPS)))
    sweep = copy.deepcopy(SWEEPS[name])
    base_name = Path(sweep["base"]).name
    base = copy.deepcopy(SCENES[Path(base_name).stem])
    sweep["base"] = "input_base.toml"
    extra: dict[str, bytes] = {}
    how = draw(st.sampled_from(["base", "base_scene", "axis", "axis_key", "table", "key", "text", "huge"]))
    expect = None
    if how == "base":
        target = draw(st.sampled_from(["missing", "folder", "itself", "chain", "nasty", "empty", "nul", "long"]))
        value = {
            "missing": "nope.toml",
            "folder": ".",
            "itself": "input.toml",
            "chain": "input_chain.toml",
            "empty": "",
            "nul": "base\x00.toml",
            "long": "x" * 5000 + ".toml",
        }
        sweep["base"] = draw(values) if target == "nasty" else value[target]
        if target == "chain":
            extra["input_chain.toml"] = toml_bytes({**sweep, "base": "input.toml"})
        mutation = f"{name}: base = {sweep['base']!r}"
    elif how == "base_scene":
        base, mutation, _ = draw(scene_dicts())
        mutation = f"{name}: base {mutation}"
    elif how in ("axis", "axis_key"):
        axes = sweep.setdefault("sweep", {})
        key = draw(st.sampled_from(sorted(axes) + DOTTED))
        if how == "axis":
            axes[key] = draw(st.one_of(values, st.lists(values, max_size=3)))
            mutation = f"{name}: [sweep] {key!r} = {axes[key]!r}"
        else:
            new = misspell(draw, key)
            axes[new] = axes.pop(key, [1.0])
            mutation = f"{name}: [sweep] {key!r} -> {new!r}"
            expect = None if new in DOTTED else new
    elif how == "table":
        table = draw(st.sampled_from(["set", "beds", "branch", "until", "sweep"]))
        current = sweep.get(table)
        if isinstance(current, dict) and current and draw(st.booleans()):
            key = draw(st.sampled_from(sorted(current)))
            current[key] = draw(values)
            mutation = f"{name}: [{table}] {key} = {current[key]!r}"
        else:
            sweep[table] = draw(
                st.one_of(values, st.just({}), st.dictionaries(st.text(max_size=8), values, max_size=2))
            )
            mutation = f"{name}: [{table}] = {sweep[table]!r}"
    elif how == "key":
        key = draw(st.sampled_from(sorted(sweep)))
        new = misspell(draw, key)
        sweep[new] = sweep.pop(key)
        mutation = f"{name}: {key} -> {new!r}"
    elif how == "huge":
        n = draw(st.sampled_from([3, 30, 1000]))
        # about n^3 runs in either mode: three axes of n values make a grid of n^3, three knobs of
        # n^3 / 3 values each (at most 5,000: past any limit) a one-at-a-time sweep of as many
        one_at_a_time = sweep.get("mode") == "one_at_a_time"
        k = min(n**3 // 3, 5_000) if one_at_a_time else n
        axes = {key: [v * (1 + i / k) for i in range(k)] for key, v in (("drive.omega", 0.1), ("plate.mass", 1.0))}
        sweep["sweep"] = {**axes, "drive.spring_constant": [0.5 + i for i in range(k)]}
        mutation = f"{name}: a sweep of {3 * k + 1 if one_at_a_time else k**3:,} runs"
    if how == "text":
        raw, what = draw(broken_text(toml_bytes(sweep)))
        mutation = f"{name}: {what}"
    else:
        raw = toml_bytes(sweep)
    return Case("sweep", {"input.toml": raw, "input_base.toml": toml_bytes(base), **extra}, mutation, expect)
