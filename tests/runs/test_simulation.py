"""Run-folder mechanics without the engine: what a resume cuts back."""

from couette_dem.engine import deck
from couette_dem.runs.run import _truncate_trace, cut_dumps


def _snapshot(step, rows=2):
    return (
        f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ATOMS\n{rows}\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
        "ITEM: ATOMS id type\n" + "".join(f"{i + 1} 2\n" for i in range(rows))
    )


def test_resume_cuts_dumps_back_to_the_restart_step(tmp_path):
    """Particle snapshots at the restart's step are written again by the resumed engine, contact
    snapshots are not; a snapshot the kill cut short goes in both."""
    whole = _snapshot(100) + _snapshot(200)
    particles, contacts = tmp_path / deck.PARTICLES_FILE, tmp_path / deck.CONTACTS_FILE
    cases = [  # (dump text, restart step, particles kept, contacts kept)
        (whole + _snapshot(300), 300, whole, whole + _snapshot(300)),
        (whole + _snapshot(300), 250, whole, whole),
        (whole + "ITEM: TIMESTEP\n30", 1000, whole, whole),
        (whole + _snapshot(300)[:-4], 1000, whole, whole),
        (whole, 1000, whole, whole),
        (whole, 100, "", _snapshot(100)),
    ]
    for text, step, kept_particles, kept_contacts in cases:
        particles.write_text(text)
        contacts.write_text(text)
        cut_dumps(tmp_path, step)
        assert particles.read_text() == kept_particles, (step, text[-40:])
        assert contacts.read_text() == kept_contacts, (step, text[-40:])
    cut_dumps(tmp_path / "nothing", 10)  # no dumps, nothing to do


def test_resume_cuts_the_trace_back_to_the_restart_step(tmp_path):
    path = tmp_path / "trace.txt"
    path.write_text("100 1 2 3 4 5\n200 1 2 3 4 5\n300 1 2 3 4 5\n400 1 2")
    _truncate_trace(path, 200)
    assert path.read_text() == "100 1 2 3 4 5\n200 1 2 3 4 5\n"
