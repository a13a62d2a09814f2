"""The physics of the uniform helix: the effects a model is assembled from (`effects`), their
registry (`registry`), the model a scene calls for (`model`), the straight fibre in torsion
(`fiber`), the isotropic analysis (`isotropic`) and what the test protocols compute
(`protocols`).
"""
