"""The compiled kernel: generated from the effects (`build`), its static numerics (`numerics`), the
threads it runs on (`chunks`).
"""
