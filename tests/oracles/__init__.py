"""Oracles only the tests use: Pinocchio on the original URDFs (pinocchio.py), the re-rooted
models' poses (reroot.py) and the whole example-robot-data corpus (corpus.py, a command)."""
