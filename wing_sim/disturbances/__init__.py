"""Atmospheric disturbances as plain data and seeded signals: discrete 1-cos gusts, Dryden / von Karman
turbulence (no model dependence; the aerodynamic gust response is `wing_sim.aero.gust`)."""
