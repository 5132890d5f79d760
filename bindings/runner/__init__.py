"""Chunked runs: store.py (a folder of Parquet chunks and their manifest, resumable) and cluster.py
(the chunks run on a local Dask cluster, a scheduler, or serially). Needs the cluster extra."""
