"""Symbolic-to-C toolchain for reaction control of flexible-base manipulators."""

__version__ = "0.1.0"
