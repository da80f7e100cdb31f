"""Package discovery that ``pyproject.toml`` cannot express (everything else is configured there).

Every regular package under ``envs/``, ``perception/`` and ``seamless_sim/`` is found automatically, and the
repository's ``assets/`` folder is installed as the data package ``seamless_assets`` (with one subpackage per
folder), which ``[tool.setuptools.packages.find]`` cannot do because the folder's name differs from the
package's.
"""

from setuptools import find_namespace_packages, find_packages, setup

CODE = ("envs", "perception", "seamless_sim")
PACKAGES = find_packages(include=[p for top in CODE for p in (top, f"{top}.*")])
PACKAGES += ["seamless_assets"] + [
    f"seamless_assets.{p}" for p in find_namespace_packages("assets", exclude=["*__pycache__*"])
]

setup(packages=sorted(PACKAGES))
