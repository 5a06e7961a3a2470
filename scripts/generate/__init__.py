"""Generators of the repository's inputs (problem files, waypoints, trajectories, pictures)."""
