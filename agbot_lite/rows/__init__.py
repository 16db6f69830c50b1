"""Crop-row detection (CAROLIF and baselines), evaluation (CRDA, IoU) and tracking (ch. 3)."""
