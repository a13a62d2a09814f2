"""Files in and out: lab data read (`data`), results written with provenance (`results`,
`outputs`), tidy CSV export (`export`), the bundled scenes and data (`paths`), the cache of
generated code (`cache`).
"""
