"""Whole runs: verification scenes, drives, auto step, multibody, thesis Table III, integrators."""
