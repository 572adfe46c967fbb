"""Analytic shapes and the vectorised ray caster."""
