"""Prepared beds: fill, settle, lay and pre-shear a cell once, keep the state in the bed store, reuse it."""
