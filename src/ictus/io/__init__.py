"""Readers and writers: recordings, gestures, gesture models and trajectories."""
