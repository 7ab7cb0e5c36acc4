"""Files in and out: Photron videos (``photron``), the runs table (``runs``), checked CSV tables
(``tables``), atomic writes (``outputs``) and the memory left (``memory``). Every stage reads and
writes through here; it imports nothing of the package but ``schema``."""
