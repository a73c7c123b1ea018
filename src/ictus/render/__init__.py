"""Figures, video and the web player."""
