"""SYNTHETIC lab-file examples (see ../README.md): tidy examples rewritten as lab files come."""
