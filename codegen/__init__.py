"""Robot descriptions -> CasADi expressions -> C (see emit.py)."""
