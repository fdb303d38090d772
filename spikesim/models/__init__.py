"""Node models, one per file (file name = NEST model name)."""
