"""ionoheal: the app layer on top of the libraries (material, fem_tensile, sph_impact,
calibration): the ``ionoheal`` command line and the demo. Nothing below it imports it."""
