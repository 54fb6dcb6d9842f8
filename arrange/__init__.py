"""arrange: tabletop-arm arrangement with an exact joint assignment-routing solver."""

__version__ = "0.1.0"
