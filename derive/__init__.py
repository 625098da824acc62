"""Symbolic derivation of the Stewart platform's dynamics (build-time only; needs sympy).

The modules follow docs/derivation.md: ``symbols`` (the state and the runtime parameters),
``kinematics`` (§1-§4, with the registries of angular-velocity maps and Jacobian variants),
``energy`` (§5, §11), ``lagrange`` (§6, §10); ``kernels`` says what each generated function
computes, ``emit`` turns kernels into numba code, ``modules`` lays out generated/.  Run
``python -m stewart_sim.derive`` (or ``make derive``).  Installed, this folder is
``stewart_sim.derive`` and generated/ is ``stewart_sim.generated``.

This package's ``__init__`` and ``fingerprint`` import nothing but the standard library,
so the runtime may check the generated code's hash without sympy.
"""
