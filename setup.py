"""The import name is ``handretarget`` while the folder stays ``app/``; the shipped configs, URDFs and generated
fixtures become package data inside it, where ``handretarget.shipped`` finds them in an installed wheel.
Everything else about the project is in pyproject.toml."""

from setuptools import find_packages, setup
from setuptools.command.build_py import build_py

DATA = {"models": ["*.yaml", "gloves/*.yaml"], "urdf": ["*.urdf", "meshes/**/*"], "fixtures": ["*.npz"]}


class DataWithoutScripts(build_py):
    """urdf/ and fixtures/ also hold the scripts that generate their files; the wheel carries the files only."""

    def find_package_modules(self, package, package_dir):
        if package.removeprefix("handretarget.") in DATA:
            return []
        return super().find_package_modules(package, package_dir)


setup(
    packages=["handretarget", *(f"handretarget.{p}" for p in find_packages("app")), *(f"handretarget.{d}" for d in DATA)],
    package_dir={"handretarget": "app", **{f"handretarget.{d}": d for d in DATA}},
    package_data={f"handretarget.{d}": globs for d, globs in DATA.items()},
    cmdclass={"build_py": DataWithoutScripts},
)
