"""biofoil: 2-D unsteady panel method for a biomimetic underwater vehicle."""

__version__ = "0.1.0"
