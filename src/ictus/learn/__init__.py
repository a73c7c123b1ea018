"""Learning the generalised gesture: DPGMM → Bakis HMM → key points → DTW → periodic non-uniform spline."""
