"""The virtual experiment: the campaign plan, the force law and its integration (``forces``), the
camera and the accelerometer, and the synthesis that writes their files. A lab with real
recordings needs none of it; it can go with the ``synthesize`` stage once params.py no longer
builds its sections."""
