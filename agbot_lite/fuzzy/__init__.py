"""Mamdani fuzzy confidence for bounding boxes, MATLAB .fis import/export (ch. 7)."""
