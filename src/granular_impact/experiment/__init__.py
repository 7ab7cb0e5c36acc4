"""The virtual experiment: the campaign plan, the force law and its integration (``forces``), the
camera and the accelerometer, and the synthesis that writes their files, with their sections of
virtual/params.yaml (``config``). A lab with real recordings needs none of it: its stage is in
virtual/dvc.yaml, which a lab deletes, and nothing a lab runs imports it."""
