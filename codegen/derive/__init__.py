"""Derivation: Pinocchio on CasADi's symbols (the bridge), the terms of the reaction problem, the
control laws, the symbolic linear algebra they need, and the pass that merges equivalent nodes."""


def derive_model(model, pin_functions=None):
    """Every function generated for a model, keyed by term (``mass``, ..., ``ctrl_mc``): the
    terms of :func:`codegen.derive.symbolic.derive` and the laws of
    :func:`codegen.derive.control.derive_control`, from the bridge's functions (run when not
    given). Most callers want :func:`codegen.emit.derived.derived_functions`, which derives
    once per generated code."""
    from .bridge import pinocchio_functions
    from .control import derive_control
    from .symbolic import derive

    pf = pin_functions if pin_functions is not None else pinocchio_functions(model)
    return {**derive(model, pf), **derive_control(model, pf)}
