"""Simulation: the C software-in-the-loop runs and the scans of the singularity measures along a
path or a logged run."""
