"""Ship the demo's prepared bed with the package, so that a fresh machine need not prepare it.

Prepares the bed of a scene (default ``scripts/demo.toml``) in a fresh store with this
machine's engine, or takes it from ``--store``, and copies its ``bed.json`` and ``bed.restart``
into ``couette_dem/beds/shipped/KEY/`` (:mod:`couette_dem.beds.store`). The bed's ``bed.json``
names the engine build that wrote it; a run on another build prepares the bed afresh.

    python3 scripts/ship_demo_bed.py [SCENE.toml] [--store DIR]

Run it again whenever the demo's bed key changes (``tests/beds/test_shipped_bed.py`` says so), and
delete the stale key's folder.
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
from pathlib import Path

from couette_dem.beds.prepare import ensure_bed
from couette_dem.beds.store import SHIPPED, SHIPPED_FILES
from couette_dem.common.files import BED_JSON
from couette_dem.engine.runner import EngineProfile
from couette_dem.scene.config import load_scene
from couette_dem.scene.plan import make_plan

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", nargs="?", default=str(ROOT / "scripts" / "demo.toml"))
    parser.add_argument("--store", default=None, help="a bed store of this machine (default: prepare in a fresh one)")
    args = parser.parse_args()
    plan = make_plan(load_scene(args.scene))
    profile = EngineProfile()
    version = profile.version()
    with tempfile.TemporaryDirectory() as tmp:
        bed = ensure_bed(plan, store=args.store or tmp, profile=profile)
        meta = json.loads((bed.folder / BED_JSON).read_text())
        if meta.get("origin") == "shipped":
            raise SystemExit(f"the bed {bed.key} is already shipped ({SHIPPED / bed.key})")
        # a store's bed made before beds recorded their engine was made by this machine's engine
        meta.setdefault("engine_version", version)
        if meta["engine_version"] != version:
            raise SystemExit(f"the bed {bed.key} was written by {meta['engine_version']!r}, this engine is {version!r}")
        target = SHIPPED / bed.key
        target.mkdir(parents=True, exist_ok=True)
        for name in SHIPPED_FILES:
            shutil.copyfile(bed.folder / name, target / name)
        (target / BED_JSON).write_text(json.dumps(meta, indent=2, default=float) + "\n")
    size = sum(f.stat().st_size for f in target.iterdir())
    print(f"shipped {bed.key} ({size / 1e6:.2f} MB) in {target}, written by {version}")


if __name__ == "__main__":
    main()
