"""PyNEST-shaped functions (one topic per file, like PyNEST's ``hl_api_*`` modules)."""
