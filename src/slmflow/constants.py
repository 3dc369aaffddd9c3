"""Physical constants used in more than one package, defined once."""

#: Standard gravity g [m/s²] (the default of flow.gravity_m_per_s2; the DEM's and the gas coupling's g).
STANDARD_GRAVITY = 9.81
#: The gravity vector of the DEM scenes [m/s²]: along −z.
GRAVITY_VECTOR = (0.0, 0.0, -STANDARD_GRAVITY)
