"""Planners (pure modules: plain data in, plans or explained failures out).

Each planner lives in its own submodule (``search`` for object search by
manipulation, ...); import them from there.

Layer 3 (pure computation): imports ``core``, ``plant``, ``mechanics`` and ``capture``, not
``estimation``; no ``pydrake.systems``.
"""
