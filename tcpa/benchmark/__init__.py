"""What the solver, the sweep and the fits cost (`bench`), against the per-point scipy loop a user
would write (`baseline`); the reports of ``tcpa benchmark``, ``tcpa accuracy`` and ``tcpa
cosserat-check`` (`reports`).
"""
