"""Linearization of every model and identification of frequencies from time responses."""
