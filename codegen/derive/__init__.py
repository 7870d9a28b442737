"""Derivation: Pinocchio on CasADi's symbols (the bridge), the terms of the reaction problem, the
control laws, the symbolic linear algebra they need, and the pass that merges equivalent nodes."""
