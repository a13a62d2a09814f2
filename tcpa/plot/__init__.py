"""Figures (matplotlib, headless) from result files (`figures`)."""
