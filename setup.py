"""The cffi extension is declared here: setuptools reads ``cffi_modules`` only from setup().

cffi builds ``bindings._drm`` against the stable ABI (it sets ``py_limited_api`` on the
extension and its C defines ``Py_LIMITED_API``), so one wheel serves every CPython from
``requires-python``'s floor on: the wheel's tag says so (cp310-abi3, not cp311-cp311).
tests/test_packaging.py checks that this tag and ``requires-python`` name the same version.
"""
from setuptools import setup

LIMITED_API = "cp310"  # = requires-python's floor (pyproject.toml)

setup(
    cffi_modules=["bindings/_build.py:ffibuilder"],
    options={"bdist_wheel": {"py_limited_api": LIMITED_API}},
)
