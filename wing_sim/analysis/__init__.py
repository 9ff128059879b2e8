"""Analyses on the model: flutter (eigenvalues, exact Theodorsen), LCO detection, prescribed-motion unsteady lift."""
