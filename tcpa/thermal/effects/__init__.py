"""Thermal effects: heat loss that follows the temperature (natural convection, radiation) and the
softening lag.
"""
