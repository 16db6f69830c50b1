"""Weed classification: models in plain torch, training, metrics, detection (ch. 4, §7.3).

torch is imported only when this package's modules are used.
"""
