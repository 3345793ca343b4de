"""The packages: ``fibersim`` with its subpackages, and the ``app/`` folder installed as ``fibersim_app``.

Under that name a user's own ``app.py`` cannot shadow it; ``panel serve app/app.py`` runs it from a checkout.
Everything else is declared in pyproject.toml.
"""

from setuptools import find_packages, setup

setup(
    packages=[*find_packages(include=["fibersim", "fibersim.*"]), "fibersim_app"],
    package_dir={"fibersim_app": "app"},
)
