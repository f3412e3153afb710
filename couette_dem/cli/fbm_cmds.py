"""Sub-command ``fbm``: fiber bundles (equal or random load sharing) loaded to failure, fitted."""

from __future__ import annotations

import argparse

from .args import add_bootstrap, add_json, count


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``fbm`` to the ``couette-dem`` parser."""
    p = sub.add_parser("fbm", help="fiber bundles (equal or random load sharing) loaded to failure, with fits")
    p.add_argument("--fibers", type=count(2), default=100, help="fibers per bundle N (>= 2; default 100)")
    p.add_argument("--bundles", type=count(1), default=10_000, help="bundles M (default 10000)")
    p.add_argument(
        "--thresholds",
        default="exponential",
        metavar="SPEC",
        help="threshold distribution: uniform, exponential, weibull:shape=2,scale=1, "
        "gumbel:loc=1,scale=0.5, gumbel_min:..., lognormal:sigma=0.5,scale=1",
    )
    p.add_argument("--sharing", choices=("equal", "random"), default="random", help="load sharing rule")
    p.add_argument("--threads", type=count(1), default=None, help="numba threads (results do not depend on it)")
    p.add_argument(
        "--keep-loads",
        type=count(0),
        default=20_000,
        help="bundles whose loads before failure enter the tail fit (default 20000)",
    )
    add_bootstrap(
        p,
        "the log-normal intervals (above 4000 bundles they come from the likelihood, and are resampled "
        "only for an irregular fit)",
        seed_help="run seed, also the bootstrap's (the result depends on nothing else)",
    )
    p.add_argument(
        "--warm-up",
        action="store_true",
        help="only compile the kernels (once per install; the next commands load them), and say where they are cached",
    )
    add_json(p)
    p.set_defaults(func=cmd_fbm)


def cmd_fbm(args: argparse.Namespace) -> int:
    from couette_dem.fbm import run_bundles, summarize
    from couette_dem.presentation.fbm_text import bundle_lines

    from .output import emit

    if args.warm_up:
        from couette_dem.fbm.warmup import format_warm_up, warm_up

        return emit(warm_up(), args.json, format_warm_up)
    res = run_bundles(
        args.fibers,
        args.bundles,
        args.thresholds,
        args.sharing,
        args.seed,
        keep_loads=args.keep_loads,
        threads=args.threads,
    )
    return emit(summarize(res, bootstrap=args.bootstrap, seed=args.seed), args.json, bundle_lines)
