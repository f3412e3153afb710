"""Run-folder mechanics without the engine: what a resume cuts back."""

from couette_dem.simulation import _truncate_dump, _truncate_trace


def _snapshot(step, rows=2):
    return (f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{rows}\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
            "ITEM: ATOMS id type\n" + "".join(f"{i + 1} 2\n" for i in range(rows)))


def test_resume_cuts_dumps_back_to_the_restart_step(tmp_path):
    path = tmp_path / "particles.dump"
    whole = _snapshot(100) + _snapshot(200)
    cases = [
        (whole + _snapshot(300), 300, whole),               # the restart's step is written again
        (whole + _snapshot(300), 250, whole),               # and everything after it
        (whole + "ITEM: TIMESTEP\n30", 1000, whole),        # a snapshot cut short by the kill
        (whole + _snapshot(300)[:-4], 1000, whole),         # cut inside its rows
        (whole, 1000, whole),                               # nothing to cut
        (whole, 100, ""),
    ]
    for text, step, expected in cases:
        path.write_text(text)
        _truncate_dump(path, step)
        assert path.read_text() == expected, (step, text[-40:])
    _truncate_dump(tmp_path / "absent.dump", 10)  # no file, nothing to do
    assert not (tmp_path / "absent.dump").exists()


def test_resume_cuts_the_trace_back_to_the_restart_step(tmp_path):
    path = tmp_path / "trace.txt"
    path.write_text("100 1 2 3 4 5\n200 1 2 3 4 5\n300 1 2 3 4 5\n400 1 2")
    _truncate_trace(path, 200)
    assert path.read_text() == "100 1 2 3 4 5\n200 1 2 3 4 5\n"
