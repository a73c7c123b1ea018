"""Preprocessing (paper §3.2): coronal-plane projection, derivative filter, bar segmentation, normalisation."""
