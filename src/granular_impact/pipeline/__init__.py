"""How the work is run: the ``granular-impact`` command, the notebook engine of the DVC stages,
and the code manifests that tie each stage to the modules it runs (``code_deps``)."""
