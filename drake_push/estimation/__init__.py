"""Object pose estimation from binary contact sensors during pushing (thesis ch. 6):
the conventional particle filter and the manifold particle filter.

Layer 3 (pure computation): imports ``core``, ``plant`` and ``mechanics``; no ``pydrake.systems``.
"""
