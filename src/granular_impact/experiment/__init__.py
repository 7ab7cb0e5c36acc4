"""The virtual experiment: the campaign plan, the force law and its integration (``forces``), the
camera and the accelerometer, and the synthesis that writes their files. A lab with real
recordings deletes this folder together with the ``synthesize`` stage."""
