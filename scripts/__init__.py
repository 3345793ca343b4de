"""Validation runs, derivations and table makers; importable (``from scripts import multiblob_reference``)."""
