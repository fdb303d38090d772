"""Saving and restoring a whole simulation."""
