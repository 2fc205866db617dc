"""ik_han."""
