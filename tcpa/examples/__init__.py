"""The bundled example data: SYNTHETIC files made by the model (labelled so), and the REAL
measurements with their provenance in ``data/``; read with :func:`tcpa.io.paths.experiments_dir`
(the project's ``experiments/`` points here)."""
