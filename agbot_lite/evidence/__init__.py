"""Dempster-Shafer evidence: mass functions, combination rules, entropies, fusion (ch. 6).

Evidence code knows nothing about images.
"""
