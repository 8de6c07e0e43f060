"""Diagnostics (energy ledger of the step, issue 11)."""
