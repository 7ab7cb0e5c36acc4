"""How the work is run: the ``granular-impact`` command, the worker pool that spreads runs over
processes or a Dask cluster, and the notebook engine of the DVC stages."""
