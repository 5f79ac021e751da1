"""Stages wired together: dumps -> datasets (and later models, evaluation)."""
