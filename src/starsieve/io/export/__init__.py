"""Exports of a navigation catalog for other tools and for the spacecraft."""
