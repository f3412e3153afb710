"""Publish a finished sweep folder's results into the docs: its table, study summary and figures.

Copies ``sweep.json``, ``study.json`` (made first with ``couette-dem study`` when missing) and
the tables and figures it lists (a one-at-a-time study's ``sensitivity.json`` and ``.png``) from
SWEEP_DIR into ``docs/data/studies/NAME/``, with ``published.json`` (the sweep file, the machine
and the date); ``docs/gen_results.py`` renders them into ``docs/results.md`` on the next
``mkdocs build``.

    python3 scripts/publish_study.py SWEEP_DIR NAME [--sweep-file scripts/studies/NAME.toml]
        [--base-from skew_sensitivity]

``--base-from STUDY``, for a sweep of one scene on beds of its own: also its ``bed_effect.json``
and ``.png``, with that study's base and changes (:func:`couette_dem.studies.bed_effect.publish`).
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from couette_dem.bench.record import stamp
from couette_dem.studies import bed_effect
from couette_dem.studies.figures import study_report

DATA = Path(__file__).resolve().parents[1] / "docs" / "data" / "studies"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("sweep_dir")
    p.add_argument("name")
    p.add_argument("--sweep-file", default=None)
    p.add_argument("--base-from", default=None, metavar="STUDY", help="a bed study: its beds against this study's base")
    args = p.parse_args(argv)
    src = Path(args.sweep_dir)
    if not (src / "study.json").is_file():
        study_report(src)
    study = json.loads((src / "study.json").read_text())
    dest = DATA / args.name
    dest.mkdir(parents=True, exist_ok=True)
    for name in ("sweep.json", "study.json", *study.get("tables", []), *study.get("figures", [])):
        shutil.copyfile(src / name, dest / name)
    info = stamp()
    machine = info["machine"]
    meta = {
        "sweep_file": args.sweep_file,
        "date": info["date"],
        "machine": f"{machine.get('processor')}, {machine.get('cpu_count')} cores",
    }
    (dest / "published.json").write_text(json.dumps(meta, indent=1) + "\n")
    if args.base_from:  # couette_dem.studies.bed_effect: the beds against that study's base
        bed_effect.publish(dest, DATA / args.base_from, DATA.parent / "bench" / "replica_scatter.json")
    print(f"published {src} as {dest}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
