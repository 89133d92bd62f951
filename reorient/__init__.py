"""reorient: turning fallen objects upright with a Franka Panda by pivoting about an edge."""

from reorient.config import smoke_test

__all__ = ["smoke_test"]
