"""Coil design: maps of the maximum work over a grid of designs (`work_maps`) and a coil for a task
(`coil`).
"""
