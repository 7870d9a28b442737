"""Linearised stability analysis along logged runs (docs/analysis.md): the closed loop of each
mode and its exact linearisation (:mod:`.linear`), poles labelled by coordinates (:mod:`.modal`),
operating points from the logs (:mod:`.points`), the analysis along a run (:mod:`.along_run`),
the switching LMIs (:mod:`.lmi`), figures (:mod:`.plots`), the HTML page (:mod:`.page`) and the
``fbm analyze`` command (:mod:`.cli`)."""

from .along_run import analyze
from .cli import add_parser
from .linear import ClosedLoop, closed_loop
from .modal import modal_analysis
from .page import write_index

__all__ = ["ClosedLoop", "add_parser", "analyze", "closed_loop", "modal_analysis", "write_index"]
