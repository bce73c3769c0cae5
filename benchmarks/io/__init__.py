"""Input/output and preprocessing: CAD readers/writers, inspect, conversion, geometry kernels."""
