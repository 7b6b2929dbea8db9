"""Rearrangement planning with pushing actions (thesis ch. 4): the action library, negative goal
regions and the monotone backward search (Reconfigure, Algorithm 2).

Layer 3 (pure computation): imports ``core``, ``plant``, ``capture``, ``mechanics`` and the other
planners of ``planning``; never ``pydrake.systems``.

Modules: ``action`` (the action interface ``(tau, nu) <- a(o, G, avoid)``: the plan, segment and
goal types), ``context`` (what one scene precomputes and the search shares: the voxel grid over the
supports, fixed pose samples and their volumes, the GoTo planner, arm models), one module per
action (``grasp``: PushGrasp and the static grasp; ``sweep``; ``pickup`` with ``placement``:
StablePoses(o) - NGR; ``goto_action``), ``reconfigure`` (Algorithm 2), ``planners`` (the pushing and
pick-and-place planners) and ``playback`` (a plan as one timed robot motion and its timeline).
"""
