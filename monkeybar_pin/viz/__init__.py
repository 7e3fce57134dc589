"""Visualisation: the MeshCat viewer, the HTML animation and the plan plots.

Only these modules import meshcat and matplotlib.
"""
