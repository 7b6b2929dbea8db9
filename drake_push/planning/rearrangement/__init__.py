"""Rearrangement planning with pushing actions (thesis ch. 4): the action library, negative goal
regions and the monotone backward search (Reconfigure, Algorithm 2).

Layer 3 (pure computation): imports ``core``, ``plant``, ``capture``, ``mechanics`` and the other
planners of ``planning``; never ``pydrake.systems``.

Modules: ``action`` (the action interface, plan and goal types), ``context`` (what one scene
precomputes: grid, volumes, GoTo planner, arm models), one module per action, ``reconfigure``
(Algorithm 2) and ``planners`` (the pushing and pick-and-place planners).
"""
