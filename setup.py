"""The Rust binary the harness's wheel ships beside the Python package: `wmr-cosim`, the
project's master, built by setuptools-rust into the wheel's scripts (installed beside the
interpreter, where `wmrharness.paths.wmr_cosim` finds it). Everything else about the package
is in pyproject.toml. A development install (scripts/setup sets WMR_HARNESS_NO_RUST=1) builds no
binary: in a checkout the harness runs the checkout's own target/release/wmr-cosim."""
import os

from setuptools import setup
from setuptools_rust import RustBin

setup(
    rust_extensions=[] if os.environ.get("WMR_HARNESS_NO_RUST") else [
        RustBin("wmr-cosim", path="wmr-cosim/Cargo.toml", args=["--locked"]),
    ],
)
