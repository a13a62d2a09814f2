"""The bundled scenes (TOML): the paper's three tables and the real muscles; read with
:func:`tcpa.io.paths.configs_dir` (the project's ``configs/`` points here)."""
