"""The analysis a lab keeps: tracking, kinematics, drag and the collapses, with the params.yaml
sections they read (``config``). It reads only what a camera records and a lab writes down, never
the virtual experiment or its truth."""
