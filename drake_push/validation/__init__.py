"""Validation (layer 5, application): predictions checked against the real MCube pushes and
against Drake's contact simulation (pushes, capture regions, clutter-grasps), and the random
benchmark scenes. Imports any layer below the demos and benchmarks."""
