"""The Markdown tables of the cost benchmarks' results: the time to a statistical answer
(``scripts/time_to_answer.py``) and the paper's cell (``scripts/paper_cell_probe.py``), as the
Performance page shows them (``docs/gen_performance.py`` fills its placeholders with them)."""

from __future__ import annotations

from couette_dem.presentation.markdown import fmt, records, table


def time_to_answer(res: dict, part: str | None = None) -> list[str]:
    """The reference against the ensemble: slips, cost and the f_s statistics."""
    ref, ens = res.get("reference") or {}, res.get("ensemble") or {}
    against = ens.get("against_reference") or {}
    head = ["run", "slips", "core-s", "slips per core-hour", "h for 500 slips on 2 cores", "atom-steps per slip"]
    head += ["f_s mean N m", "f_s std N m", "f_s skewness"]
    iv = ref.get("intervals_95") or {}

    def with_interval(k: str) -> str:
        low, high = (iv.get(k) or [None, None])[:2]
        return f"{fmt(ref.get(k), 4)} [{fmt(low, 4)}, {fmt(high, 4)}]"

    def against_ref(k: str) -> str:
        same = against.get(k)
        return f"{fmt(ens.get(k), 4)} ({'same' if same else 'differs'})" if same is not None else fmt(ens.get(k), 4)

    common = ("n_slips", "core_seconds", "slips_per_core_hour", "hours_for_500_on_2_cores", "atom_steps_per_slip")
    rows = [
        [
            f"reference `{ref.get('folder')}`",
            *(fmt(ref.get(k)) for k in common),
            *map(with_interval, ("mean", "std", "skewness")),
        ],
        [
            f"ensemble `{ens.get('scene')}`, seeds {', '.join(str(s) for s in ens.get('seeds', []))}",
            *(fmt(ens.get(k)) for k in common),
            *map(against_ref, ("mean", "std", "skewness")),
        ],
    ]
    lines = [
        "Brackets: the reference's 95 % bootstrap intervals; same / differs: whether the 95 % interval of the "
        "difference, ensemble minus reference, includes 0.",
        "",
    ]
    skip = res.get("skip", "auto")
    measuring = sum(float(m.get("measure_time") or 0.0) for m in ens.get("members", []))
    tail = [
        "",
        f"The ensemble: {fmt(res.get('speedup'))}x the reference's slips per core-hour, "
        f"{fmt(res.get('work_ratio'))}x less work per slip (atom-steps, frozen atoms counted). "
        f"Transient left out of each run: {'its own (MSER-5)' if skip == 'auto' else fmt(skip) + ' s'}.",
    ]
    if measuring and ref.get("wall_time"):
        tail[-1] += (
            f" Measuring wall time: reference {fmt(ref.get('wall_time'))} s, ensemble {fmt(measuring)} s over "
            f"{len(ens.get('members', []))} run(s); bed {fmt(ref.get('bed_wall_time'))} s for the reference."
        )
    return lines + table(head, rows) + tail


def paper_cell(res: dict, part: str | None = None) -> list[str]:
    """The probe of the paper's cell: its figures, each probe's rate, the cluster's prediction."""
    full, bed, base = res.get("full_scene") or {}, res.get("bed") or {}, res.get("frozen_base") or {}
    rows = [
        ["grains / atoms", f"{fmt(res.get('n_grains'))} / {fmt(res.get('n_atoms'))}"],
        ["frozen / moving (engine)", f"{fmt(base.get('n_frozen'))} / {fmt(base.get('n_moving'))}"],
        ["probe's bed: settled / plate landed", f"{fmt(bed.get('settled'))} / {fmt(bed.get('plate_landed'))}"],
        ["measuring: steps, wall s", f"{fmt(res.get('measure_steps'))}, {fmt(res.get('measure_wall_time_s'))}"],
        [
            "atom-steps/s (per core)",
            f"{fmt(res.get('atom_steps_per_s'))} ({fmt(res.get('atom_steps_per_s_per_core'))})",
        ],
        [
            "peak RSS per rank, MB (check's model)",
            f"{fmt(res.get('peak_rss_mb_per_rank'))} ({fmt(res.get('predicted_memory_per_rank_mb'))})",
        ],
        [
            "full scene: simulated s, atom-steps",
            f"{fmt(full.get('simulated_s'))}, {fmt(float(full.get('atom_steps') or 'nan'))}",
        ],
        ["full scene: core-hours at the measured rate", fmt(full.get("core_hours_at_measured_rate"))],
        [
            f"full scene: wall hours on {fmt(full.get('ranks'))} ranks, perfect scaling",
            fmt(full.get("wall_hours_on_its_ranks_if_perfect")),
        ],
    ]
    out = table(["probe on " + fmt(res.get("ranks")) + " ranks", "value"], rows)
    eff, split = res.get("measured_efficiency") or {}, res.get("cluster") or {}
    if res.get("probes"):
        lo, hi = eff.get("ranks") or [None, None]
        out += ["", f"Each probe, from one bed; {fmt(hi)} ranks against {fmt(lo)}, rate per core over rate per core:"]
        out += [f"**{fmt(eff.get('value'))}**.", ""] + records(res["probes"], PROBE_COLUMNS)
    if split.get("rows"):
        out += [
            "",
            f"The full scene on a cluster, from the {fmt(res.get('ranks'))}-rank probe's rate per core (a model",
        ]
        out += [f"past it). By the one-half rule the engine stops scaling at **{fmt(split.get('stops_scaling_at'))}"]
        out += ["ranks**.", ""] + records(split["rows"], CLUSTER_COLUMNS)
    return out


#: the paper cell's tables: (header, key) per column
PROBE_COLUMNS = [
    ("ranks", "ranks"),
    ("started", "probe_started"),
    ("measuring wall s", "measure_wall_time_s"),
    ("atom-steps/s", "atom_steps_per_s"),
    ("per core", "atom_steps_per_s_per_core"),
    ("peak RSS per rank MB", "peak_rss_mb_per_rank"),
    ("check's model MB", "predicted_memory_per_rank_mb"),
]
CLUSTER_COLUMNS = [
    ("ranks", "ranks"),
    ("grid", "grid"),
    ("engine's own", "engine_grid"),
    ("imbalance", "imbalance"),
    ("halo", "halo"),
    ("load", "load"),
    ("atoms per rank", "atoms_per_rank"),
    ("efficiency", "efficiency"),
    ("core-hours", "core_hours"),
    ("wall hours", "wall_hours"),
]


def static_torques(res: dict) -> list[str]:
    """The static torques of a stick-slip stiffness result, pooled per modulus: slips, mean and
    std with their 95 % intervals, and each stiffer modulus against the softest."""
    rows = []
    for modulus, e in (res.get("static_torques") or {}).items():
        iv = e.get("intervals_95") or {}
        vs = e.get("against_softest") or {}
        diff, div = vs.get("difference") or {}, vs.get("difference_intervals") or {}

        def with_iv(k: str, iv=iv, e=e) -> str:
            lo, hi = (iv.get(k) or [None, None])[:2]
            return f"{fmt(e.get(k), 4)} [{fmt(lo, 3)}, {fmt(hi, 3)}]"

        def against(k: str, diff=diff, div=div, vs=vs) -> str:
            if k not in diff:
                return "-"
            lo, hi = (div.get(k) or [None, None])[:2]
            return f"{fmt(diff[k], 3)} [{fmt(lo, 3)}, {fmt(hi, 3)}] {'same' if vs.get(k) else 'differs'}"

        rows.append(
            [
                fmt(float(modulus)),
                fmt(e.get("n_slips")),
                with_iv("mean"),
                with_iv("std"),
                against("mean"),
                against("std"),
            ]
        )
    head = ["E (Pa)", "slips", "f_s mean (N m)", "f_s std (N m)", "mean: minus softest", "std: minus softest"]
    return table(head, rows)


def _diff(value: float | None, relative: bool, signed: bool = True) -> str:
    """A paired difference, a margin or a spread: in % when ``relative``, else absolute."""
    if value is None:
        return "-"
    sign = "+" if signed else ""
    return f"{100 * value:{sign}.1f}%" if relative else f"{value:{sign}.3g}"


def _bounds(bounds, relative: bool, signed: bool = True) -> str:
    if bounds is None:
        return "-"
    return f"[{_diff(bounds[0], relative, signed)}, {_diff(bounds[1], relative, signed)}]"


def equivalence_rows(res: dict) -> tuple[list[str], list[list[str]]]:
    """The still base's equivalence table (``scripts/bench_still_base.py --paired``): per depth
    and statistic, frozen against unfrozen, the paired pairs, mean difference, its 95 % and the
    TOST's 90 % intervals, the TOST p-value, the verdict and the seeds the interval needs."""
    table_ = res.get("equivalence") or {}
    alpha = table_.get("alpha", 0.05)
    head = ["moving (frozen below)", "statistic", "margin", "pairs", "mean difference"]
    head += [f"{100 * (1 - alpha):g} % interval", f"{100 * (1 - 2 * alpha):g} % interval (TOST)", "p (TOST)"]
    head += ["verdict", "seeds needed (observed / at 0)"]
    rows = []
    layers = res.get("layers")
    for depth in table_.get("depths", []):
        moving = depth.get("moving")
        below = f" ({fmt(layers - moving)} d)" if layers is not None and moving is not None else ""
        for k, (name, t) in enumerate(depth.get("tests", {}).items()):
            rel = bool(t.get("relative"))
            margin = t.get("margin")
            rows.append(
                [
                    f"{fmt(moving)} d{below}" if k == 0 else "",
                    name,
                    "±" + _diff(margin, rel, signed=False),
                    fmt(t.get("n")),
                    _diff(t.get("mean"), rel),
                    _bounds(t.get("interval"), rel),
                    _bounds(t.get("tost_interval"), rel),
                    fmt(t.get("p_equivalence"), 2),
                    t.get("verdict", "-"),
                    f"{fmt(t.get('seeds_needed'))} / {fmt(t.get('seeds_needed_at_zero'))}",
                ]
            )
    return head, rows


def noise_rows(res: dict) -> tuple[list[str], list[list[str]]]:
    """The unfrozen seeds' noise: per statistic the seeds, their mean with its 95 % interval, the
    seed-to-seed spread with its 95 % chi-square interval (relative in %), and the paired
    differences' spread at each depth (what the pairing leaves)."""
    table_ = res.get("equivalence") or {}
    depths = table_.get("depths", [])
    head = ["statistic", "seeds", "unfrozen mean [95 %]", "seed noise [95 %]"]
    head += [f"paired spread, {fmt(d.get('moving'))} d moving" for d in depths]
    rows = []
    for name, n in (table_.get("noise") or {}).items():
        rel = bool(((depths[0]["tests"].get(name) or {}).get("relative")) if depths else True)
        mean_iv = n.get("mean_interval") or [None, None]
        noise_iv = n.get("noise_interval")
        noise = "-" if n.get("noise") is None else f"{_diff(n['noise'], rel, False)} {_bounds(noise_iv, rel, False)}"
        rows.append(
            [
                name,
                fmt(n.get("n")),
                "-" if n.get("mean") is None else f"{fmt(n['mean'], 4)} [{fmt(mean_iv[0], 4)}, {fmt(mean_iv[1], 4)}]",
                noise,
                *(_diff((d["tests"].get(name) or {}).get("sd"), rel, False) for d in depths),
            ]
        )
    return head, rows


def _left_out(res: dict) -> str:
    """The pairs the wall-time ratio leaves out (a run resumed before its killed part was recorded)."""
    n = res.get("wall_time_pairs_left_out") or 0
    return (
        f" ({n} pair(s) left out: a run of theirs was resumed before a killed invocation's time was recorded)"
        if n
        else ""
    )


def _seeds(res: dict) -> str:
    """The seeds of the paired bench: their number, or those finished of those planned."""
    done, planned = res.get("seeds_done"), res.get("seeds")
    return fmt(planned) if done is None or done == planned else f"{fmt(done)} (of {fmt(planned)} planned)"


def still_equivalence(res: dict, part: str | None = None) -> list[str]:
    """The Performance page's tables of the paired still-base bench: the equivalence table
    (default) or the unfrozen seeds' noise (``part="noise"``)."""
    if part == "noise":
        return table(*noise_rows(res))
    pairs = res.get("paired_beds") or {}
    ratio = res.get("wall_time_ratio") or {}
    walls = "; ".join(
        f"{m} d moving {fmt(r.get('mean'))} ({fmt(r.get('min'))}-{fmt(r.get('max'))})" for m, r in ratio.items()
    )
    lines = [
        f"{fmt(res.get('n_grains'))} grains, {fmt(res.get('layers'))} d deep"
        f"{', the stick-slip cell' if res.get('stick_slip') else ''}, {_seeds(res)} seeds, "
        f"{fmt(res.get('measure_time'))} s measured. Each seed's runs from one prepared bed: "
        f"{fmt(pairs.get('one_bed_per_seed'))}; the seeds' beds all differ: "
        f"{fmt(pairs.get('beds_differ_between_seeds'))}. "
        f"Wall time frozen / unfrozen, paired mean (range): {walls or '-'}{_left_out(res)}.",
        "",
    ]
    return lines + table(*equivalence_rows(res)) + ["", _safe_depths(res)]


def _safe_depths(res: dict) -> str:
    """Which depths the paired bench shows safe: for a study of fluctuations (every statistic of
    the depth's tests equivalent, as :func:`couette_dem.bench.still_equivalence.verdicts` reads
    it) and for the mean torque alone."""
    depths = (res.get("equivalence") or {}).get("depths") or []
    tests = {f"{d['moving']:g} d": {name: t["verdict"] for name, t in d["tests"].items()} for d in depths}
    every = [m for m, v in tests.items() if all(x == "equivalent" for x in v.values())]
    mean = [m for m, v in tests.items() if v.get("mean") == "equivalent"]

    def shown(found: list[str]) -> str:
        return ", ".join(found) + " moving" if found else "no depth"

    return (
        f"**Safe for a study of fluctuations** (every statistic equivalent): {shown(every)}. "
        f"**Safe for the mean torque** (and so mu_eff): {shown(mean)}."
    )
