"""A killed engine invocation, recorded when its run is resumed (couette_dem.runs.interrupted):
its wall time from the start the provenance wrote to the screen file's last write, its atom
steps to the last whole row of trace.txt, the marker cleared; and the marker and the flag as
provenance.json keeps them. No engine (the engine's case: tests/runs/test_faults.py)."""

import os

import pytest

from couette_dem.runs.folder import RunFolder
from couette_dem.runs.interrupted import last_sample_step, record_killed, under_way
from couette_dem.runs.provenance import Invocation, Provenance

ROW = "{step} -0.29 0.052 0.299 -0.149 0.0302\n"


def _folder(tmp_path, steps, cut_last=False):
    folder = RunFolder(tmp_path / "run")
    folder.path.mkdir()
    rows = "".join(ROW.format(step=s) for s in steps)
    if cut_last:
        rows += "9999 -0.29 0.05"  # the row the kill cut short
    folder.trace_text.write_text(rows)
    folder.screen.write_text("LIGGGHTS (Version ...)\n")
    return folder


def test_the_killed_invocation_counts_its_time_and_steps(tmp_path):
    folder = _folder(tmp_path, [1000, 1019, 1038, 1057], cut_last=True)
    start = 1_800_000_000.0
    os.utime(folder.screen, (start + 95.5, start + 95.5))  # its last line, 95.5 s after the start
    earlier = Invocation(ranks=1, wall_time_s=40.0, first_step=0, atom_steps=500 * 800, returncode=0)
    prov = under_way(Provenance(ranks=2, invocations=(earlier,)), 800, 2, now=start)
    assert prov.running == {"since": start, "first_step": 800, "ranks": 2}
    after = record_killed(prov, folder, n_atoms=500)
    assert after.running is None and after.invocations[0] == earlier
    killed = after.invocations[1]
    assert killed.killed and killed.returncode is None and killed.ranks == 2
    assert killed.wall_time_s == pytest.approx(95.5) and killed.first_step == 800
    assert killed.atom_steps == 500 * (1057 - 800)  # to the last whole row, not the cut one
    assert record_killed(after, folder, n_atoms=500) == after  # nothing under way: nothing added


def test_without_rows_or_screen_the_killed_invocation_counts_nothing_it_cannot_see(tmp_path):
    folder = _folder(tmp_path, [])
    folder.screen.unlink()
    after = record_killed(under_way(Provenance(ranks=1), 0, 1, now=1.0e9), folder, n_atoms=500)
    (killed,) = after.invocations
    assert killed.killed and killed.wall_time_s == 0.0 and killed.atom_steps == 0
    assert last_sample_step(folder.trace_text) is None and last_sample_step(tmp_path / "none.txt") is None


def test_the_marker_and_the_flag_round_trip_and_an_ended_run_writes_neither(tmp_path):
    prov = under_way(Provenance(ranks=1), 0, 1, now=5.0)
    again = Provenance.from_json(prov.to_json())
    assert again.running == {"since": 5.0, "first_step": 0, "ranks": 1}
    ended = Provenance(ranks=1, invocations=(Invocation(ranks=1, wall_time_s=3.0, returncode=0),))
    data = ended.to_json()
    assert "running" not in data and "killed" not in data["invocations"][0]  # as older folders have it
    killed = Provenance(ranks=1, invocations=(Invocation(ranks=1, wall_time_s=3.0, killed=True),))
    assert Provenance.from_json(killed.to_json()).invocations[0].killed
