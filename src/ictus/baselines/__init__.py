"""Alternatives to the key-point method, with the same estimator interface: uniform spline, GMR, DBA, mean."""
