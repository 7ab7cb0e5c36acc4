"""Files in and out: Photron videos (``photron``), the runs table (``runs``), checked CSV tables
(``tables``) and atomic writes (``outputs``). Every stage reads and writes through here; it imports
nothing else of the package."""
