"""6-DOF winged-rocket plant: rigid body, WGS84, US-1976 atmosphere, aerodynamic database, wind, gusts, turbulence."""
