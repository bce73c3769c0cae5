"""Tools around a run: visualisation and parameter sweeps."""
