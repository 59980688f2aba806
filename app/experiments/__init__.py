"""Experiments that reproduce the papers' tables on the simulated hand."""
