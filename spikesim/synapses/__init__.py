"""Synapse models, one per file (NEST names)."""
