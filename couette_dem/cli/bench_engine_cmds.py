"""Sub-commands of ``bench`` that time the engine and the reading of its output: ``bench engine``
(throughput, serial against MPI ranks), ``bench dumps`` (the dump reader against numpy.loadtxt)
and ``bench timestep`` (time step against error). :mod:`couette_dem.cli.bench_cmds` registers
them under ``bench``."""

from __future__ import annotations

import argparse
import sys

from couette_dem.common import files

from .args import add_beds, add_json, add_result, count, real
from .output import emit

#: a scene file of the runs: the README's figures are of the demo's
SCENE_HELP = "scene file (TOML); the figures in docs/performance.md are of scripts/demo.toml"


def _add_out(p: argparse.ArgumentParser, what: str, name: str) -> None:
    p.add_argument(
        "--out", default=None, metavar="DIR", help=f"keep {what} and the result ({name}) in DIR (default: nothing kept)"
    )


def register(inner: argparse._SubParsersAction) -> None:
    """Add ``engine``, ``dumps`` and ``timestep`` to the sub-commands of ``bench``."""
    p = inner.add_parser("engine", help="engine throughput, serial against MPI ranks, side by side in one run")
    p.add_argument("scene", help=SCENE_HELP)
    p.add_argument(
        "--ranks",
        type=count(1),
        metavar="N",
        nargs="+",
        default=[1, 2],
        help="MPI rank counts, run in alternation (default 1 2)",
    )
    p.add_argument(
        "--repeats", type=count(1), metavar="N", default=1, help="runs per rank count, medians reported (default 1)"
    )
    p.add_argument(
        "--measure-time",
        type=real(0.0, strict=True),
        default=0.5,
        metavar="S",
        help="s measured per run, with no spin-up (default 0.5)",
    )
    add_beds(p)
    _add_out(p, "the runs", files.ENGINE_THROUGHPUT_JSON)
    add_result(p, "docs/data/bench/engine.json")
    add_json(p)
    p.set_defaults(func=cmd_engine)

    p = inner.add_parser("dumps", help="throughput of the dump reader against numpy.loadtxt on the same file")
    p.add_argument("--file", default=None, metavar="DUMP", help="a text dump to read (default: write a contact dump)")
    p.add_argument(
        "--snapshots", type=count(1), metavar="N", default=50, help="snapshots of the written dump (default 50)"
    )
    p.add_argument(
        "--rows",
        type=count(1),
        metavar="N",
        default=20000,
        help="rows per snapshot of the written dump, +-10 %% (default 20000)",
    )
    p.add_argument(
        "--repeats", type=count(1), metavar="N", default=3, help="timings per reader, medians reported (default 3)"
    )
    _add_out(p, "the written dump", files.DUMP_READER_JSON)
    add_result(p, "docs/data/bench/dumps.json")
    add_json(p)
    p.set_defaults(func=cmd_dumps)

    p = inner.add_parser("timestep", help="time step against error: cost and torque statistics per time step")
    p.add_argument("scene", help=SCENE_HELP)
    p.add_argument(
        "--fractions",
        type=real(0.0, strict=True),
        nargs="+",
        default=[0.05, 0.1, 0.2, 0.3],
        metavar="F",
        help="time steps in Rayleigh times; the finest is the reference (default 0.05 0.1 0.2 0.3)",
    )
    p.add_argument(
        "--seeds", type=count(1), metavar="N", nargs="+", default=[1, 2, 3], help="seeds of the pour (default 1 2 3)"
    )
    p.add_argument(
        "--measure-time", type=real(0.0, strict=True), default=0.5, metavar="S", help="s measured per run (default 0.5)"
    )
    p.add_argument("--spinup-time", type=real(0.0), default=0.3, metavar="S", help="s of spin-up per run (default 0.3)")
    add_beds(p)
    _add_out(p, "the runs", files.TIMESTEP_JSON)
    add_result(p, "docs/data/bench/timestep.json")
    add_json(p)
    p.set_defaults(func=cmd_timestep)


def _say(text: str) -> None:
    """Progress of a run, on stderr (stdout is the report's)."""
    print(text, file=sys.stderr)


def cmd_engine(args: argparse.Namespace) -> int:
    from couette_dem.bench import engine_throughput, record

    res = engine_throughput.engine_throughput(
        args.scene,
        ranks=args.ranks,
        repeats=args.repeats,
        measure_time=args.measure_time,
        beds=args.beds,
        out=args.out,
        say=_say,
    )
    res = record.write_result(res, args.result)
    return emit(res, args.json, lambda _: engine_throughput.format_report(res))


def cmd_dumps(args: argparse.Namespace) -> int:
    from couette_dem.bench import dump_reader, record

    res = dump_reader.dump_reader_benchmark(
        args.file, snapshots=args.snapshots, rows=args.rows, repeats=args.repeats, out=args.out
    )
    res = record.write_result(res, args.result)
    return emit(res, args.json, lambda _: dump_reader.format_report(res))


def cmd_timestep(args: argparse.Namespace) -> int:
    from couette_dem.bench import record, timestep

    res = timestep.timestep_benchmark(
        args.scene,
        fractions=args.fractions,
        seeds=args.seeds,
        measure_time=args.measure_time,
        spinup_time=args.spinup_time,
        beds=args.beds,
        out=args.out,
        say=_say,
    )
    res = record.write_result(res, args.result)
    return emit(res, args.json, lambda _: timestep.format_report(res))
