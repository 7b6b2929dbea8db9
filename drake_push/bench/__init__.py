"""Benchmarks that reproduce the thesis' tables and figures (``drake-push bench ...``; layer 5,
application: imports any layer below the command line, validation included)."""
