"""vnav: vision-based navigation of a cart with a pan camera, on the hybrid framework."""

__version__ = "0.1.0"
