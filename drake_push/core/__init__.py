"""Foundations (layer 1): errors, bounded input reading and output paths, SE(2), convex geometry,
object outlines, the object and robot facts, pose uncertainty and the world model. Imports nothing
of the package; of Drake only its math types (``pydrake.math``, ``pydrake.common``)."""
