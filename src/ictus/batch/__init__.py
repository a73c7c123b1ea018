"""Batch runs: a PLAN of ictus jobs (learn, preprocess, conduct, benchmark cells) run on Dask, one folder per job.

``plan`` reads and checks the PLAN with the real commands' parsers, ``jobs`` runs one job on a worker,
``engine`` opens the cluster and drives the run, ``summary`` writes the table. The CLI is ``ictus batch``.
"""
