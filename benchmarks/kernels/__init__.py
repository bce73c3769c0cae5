"""Kernel timings: elements, force models, contact, Newton matrix, step overhead, solver profile."""
