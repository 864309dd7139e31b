"""Shared test helpers: hand-made motions, random configurations, script runners, a viewer
process."""
