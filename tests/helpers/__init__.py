"""Shared test helpers: hand-made motions, script runners, a viewer process."""
