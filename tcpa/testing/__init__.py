"""Tools that check the numerics, as ``numpy.testing`` does for numpy: an independent reference
solver (`reference`), generated scenes (`scenegen`), a Cosserat-rod check (`cosserat`), what
accuracy costs (`accuracy`) and SYNTHETIC data made by the model (`synthetic`).
"""
