"""``python -m bindings.sweep [STUDY] [--out DIR]``: the paper's studies (see __main__.py)."""
