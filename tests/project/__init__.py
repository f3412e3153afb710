"""Tests of the project as a whole: its docs, its layout and lint, its stored decks, its generated pages."""
