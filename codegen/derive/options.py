"""What the derivation adds to CasADi's code generation of Pinocchio's algorithms, as switches.

The generator uses :data:`PROJECT`, every addition on.  :data:`PLAIN` switches them all off: the
same Pinocchio algorithms on SX through the bridge, the laws' equations as written, CasADi's own
common-subexpression elimination only.  The benchmark generates it as its plain code-generation
column (``bench/plain.py``), to show what the additions are worth.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Derivation:
    """Switches of the derivation.

    Attributes
    ----------
    merge_nodes : bool
        Merge the nodes that compute the same function after CasADi's CSE
        (:func:`codegen.derive.equivalence.merge_equivalent`).
    snap_roundoff : bool
        The bridge snaps the URDF's round-off (exact right angles, ``--no-snap`` otherwise).
    factored : bool
        The laws' factored routes (:mod:`codegen.derive.control`): det A, the reaction margin
        and the VS null-space term from the QR of ``J_e^T``, the model-consistent ``Vdot_b`` in
        that QR's coordinates, ``(d/dt H_bm) qdot`` from the RNEA and the torque from the RNEA
        where either has fewer operations.  Off: det A from its own factorisation, the
        projector ``P_Je = I - J_e^+ J_e`` and normal equations for ``(H_bm P_Je)^+``,
        ``Vdot_b`` from the Jacobian of ``qddot_r`` in it, ``(d/dt H_bm) qdot`` by AD of
        ``H_bm qdot``, and eq. 17 from the CRBA's blocks.
    label : str
        Inserted into the functions' names, ``<model>_<label>_<term>`` (none when empty), so
        that both derivations can be linked into one program.
    """

    merge_nodes: bool = True
    snap_roundoff: bool = True
    factored: bool = True
    label: str = ""

    def function_name(self, model_name, term):
        """The name of a derived function: ``<model>[_<label>]_<term>``."""
        return "_".join(part for part in (model_name, self.label, term) if part)


PROJECT = Derivation()
PLAIN = Derivation(merge_nodes=False, snap_roundoff=False, factored=False, label="plain")
