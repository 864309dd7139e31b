"""Shared test helpers: hand-made motions, moving flies, random configurations, the
swatter's and links' shapes sampled independently, script runners, a viewer process."""
