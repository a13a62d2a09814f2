"""Validation on real data: shipped datasets, physical bounds, fits scored by information criteria
and held-out error (`fits`), and transfer between specimens (`transfer`).
"""
