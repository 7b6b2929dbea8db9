"""Visualisation (layer 5, application support): Meshcat recording and standalone replays,
figures, text tables. Imports the layers below; validation, demos, benchmarks and the CLI use it."""
