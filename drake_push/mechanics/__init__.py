"""Quasi-static pushing mechanics (thesis ch. 2.1, appendix A): footprints,
limit surfaces, point contact, pushers and batched push simulation.

Layer 3 (pure computation, its base): imports ``core`` and ``plant``; no ``pydrake.systems``.
"""
