"""Fitting the model to data: the objective (`objective`), the fast route (`fast`), the paper route
(`optuna_study`), resamples (`resample`) and the torsion table (`torsion`).
"""
