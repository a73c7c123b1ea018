"""Robot side: PD tracking simulation (paper Eq. 1) and target export."""
