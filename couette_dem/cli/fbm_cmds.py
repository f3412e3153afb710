"""Sub-commands ``fbm`` (bundles loaded to failure, fitted) and ``fbm-bench`` (timings)."""

import json
import math


def register(sub):
    p = sub.add_parser("fbm", help="fiber bundles (equal or random load sharing) loaded to failure, with fits")
    p.add_argument("--fibers", type=int, default=100, help="fibers per bundle N (>= 2; default 100)")
    p.add_argument("--bundles", type=int, default=10_000, help="bundles M (default 10000)")
    p.add_argument(
        "--thresholds",
        default="exponential",
        metavar="SPEC",
        help="threshold distribution: uniform, exponential, weibull:shape=2,scale=1, "
        "gumbel:loc=1,scale=0.5, gumbel_min:..., lognormal:sigma=0.5,scale=1",
    )
    p.add_argument("--sharing", choices=("equal", "random"), default="random", help="load sharing rule")
    p.add_argument("--seed", type=int, default=0, help="run seed (the result depends on nothing else)")
    p.add_argument("--threads", type=int, default=None, help="numba threads (results do not depend on it)")
    p.add_argument(
        "--keep-loads",
        type=int,
        default=20_000,
        help="bundles whose loads before failure enter the tail fit (default 20000)",
    )
    p.add_argument("--bootstrap", type=int, default=0, help="bootstrap resamples for the log-normal intervals")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_fbm)

    p = sub.add_parser("fbm-bench", help="bundles/s of the compiled kernel against the plain-Python loop")
    p.add_argument("--fibers", type=int, default=100, help="fibers per bundle (default 100)")
    p.add_argument("--bundles", type=int, default=100_000, help="bundles for the compiled kernel")
    p.add_argument("--python-bundles", type=int, default=300, help="bundles for the plain-Python loop")
    p.add_argument("--thresholds", default="weibull:shape=2", metavar="SPEC", help="threshold SPEC")
    p.add_argument("--repeats", type=int, default=3, help="timings per figure (median reported)")
    p.add_argument("--threads", type=int, default=1, help="numba threads (default 1: one core)")
    p.add_argument("--els-bundles", type=int, default=100_000, help="bundles of the ELS timings")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=cmd_bench)


def _clean(obj):
    """JSON-safe copy: NaN/inf -> None, numpy scalars -> Python numbers."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if hasattr(obj, "item") and not hasattr(obj, "__len__"):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _fmt(value, spec=".4g"):
    return "-" if value is None else format(value, spec)


def cmd_fbm(args):
    from couette_dem.common.errors import ConfigError

    from ..fbm import run_bundles, summarize

    if args.keep_loads < 0:
        raise ConfigError("--keep-loads", args.keep_loads, "an integer >= 0")
    if args.bootstrap < 0:
        raise ConfigError("--bootstrap", args.bootstrap, "an integer >= 0")
    res = run_bundles(
        args.fibers,
        args.bundles,
        args.thresholds,
        args.sharing,
        args.seed,
        keep_loads=args.keep_loads,
        threads=args.threads,
    )
    summ = _clean(summarize(res, bootstrap=args.bootstrap, seed=args.seed))
    if args.json:
        print(json.dumps(summ, indent=2))
        return 0
    st, ln, tail, bursts = summ["strength"], summ["lognormal"], summ["load_tail"], summ["bursts"]
    print(
        f"{summ['sharing']} sharing, N = {summ['fibers']}, M = {summ['bundles']}, "
        f"thresholds {summ['thresholds']}, seed {summ['seed']}"
    )
    print(f"strength S/N: mean {st['mean']:.5g}, std {st['std']:.4g}, skewness {_fmt(st['skewness'], '.3f')}")
    if ln:
        print(
            f"shifted log-normal: sigma {ln['sigma']:.4g}, f0 {ln['f0']:.5g}, fbar {ln['fbar']:.5g}, "
            f"KS p {ln['ks_pvalue']:.3g}; Gaussian KS p {summ['gaussian']['ks_pvalue']:.3g}; "
            f"shape: {summ['preferred']} (D = {summ['evidence']['statistic']:.3g}, "
            f"threshold {summ['evidence']['threshold']:.3g})"
        )
    if tail:
        print(
            f"loads before final rupture, above their mean ({tail['n']} loads): exponential rate "
            f"{tail['rate']:.4g}/mean; stretched exponential beta {tail['beta']:.4g} "
            f"+- {_fmt(tail['beta_stderr'], '.2g')}"
        )
    exponent = bursts.get("exponent")
    print(
        f"bursts: exponent {_fmt(exponent, '.3f')} over sizes [{bursts['dmin']}, {bursts['dmax']}]"
        f", mean final cascade {bursts['final_mean']:.1f} fibers"
    )
    print(f"elapsed {summ['elapsed_s']:.2f} s")
    return 0


def cmd_bench(args):
    from ..fbm.bench import benchmark, format_benchmark

    res = benchmark(
        n_fibers=args.fibers,
        n_bundles=args.bundles,
        python_bundles=args.python_bundles,
        thresholds=args.thresholds,
        repeats=args.repeats,
        threads=args.threads,
        els_bundles=args.els_bundles,
    )
    print(json.dumps(_clean(res), indent=2) if args.json else format_benchmark(res))
    return 0
