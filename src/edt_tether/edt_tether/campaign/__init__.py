"""Campaigns: many closed-loop runs of one SPEC, on Dask distributed, into Parquet.

:mod:`.spec` reads and checks a SPEC and turns it into cases; :mod:`.engine` runs the cases in
chunks on a Dask cluster (local or ``--scheduler``) and keeps every finished chunk;
:mod:`.command` is ``edt campaign``.
"""
