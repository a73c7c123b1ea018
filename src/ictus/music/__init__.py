"""Music: beat tracking, meter and downbeats, loudness, goal-point adaptation and demo music synthesis."""
