"""Benchmarks of icada and solver (not installed): one harness, folders by purpose, run_all.py."""
