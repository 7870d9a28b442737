"""Linearised stability analysis along logged runs (docs/analysis.md)."""

from .along_run import (ClosedLoop, add_parser, analyze, closed_loop, modal_analysis, references,  # noqa: F401
                        write_index)
