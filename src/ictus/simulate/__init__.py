"""The demonstration simulator: five 4/4 conducting models, human variability and the ground truth."""
