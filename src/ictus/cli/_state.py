"""Process-wide CLI flags set by the root callback."""

VERBOSE = False
