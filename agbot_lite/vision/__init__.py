"""Image geometry and segmentation: homography, vegetation indices, image quality.

Vision code knows nothing about fusion or decisions; it turns camera images into masks,
warped views and statistics.
"""
