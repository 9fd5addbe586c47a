"""Figures: map results and a structure's node graph (matplotlib)."""
