"""The engine is given the same input files, byte for byte, as the stored copies made before
the package was rearranged (``tests/golden_decks.py`` says what is rendered and how)."""

import pytest

from tests.golden_decks import STORED, render_all

RENDERED = render_all()


def test_every_stored_deck_is_still_rendered():
    stored = sorted(str(p.relative_to(STORED)) for p in STORED.rglob("*") if p.is_file())
    assert stored == sorted(RENDERED)


@pytest.mark.parametrize("rel", sorted(RENDERED))
def test_deck_is_byte_for_byte_the_stored_copy(rel):
    assert (STORED / rel).read_bytes() == RENDERED[rel].encode()
