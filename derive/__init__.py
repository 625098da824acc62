"""Symbolic derivation of the Stewart platform's dynamics (build-time only).

The modules follow MODEL.md: ``kinematics`` (sections 1-4), ``energy`` (section 5),
``lagrange`` (section 6); ``kernels`` chooses what each generated function computes and
``emit`` turns it into numba code.  Run ``python -m derive`` (or ``make derive``).

This package's ``__init__`` and ``fingerprint`` import nothing but the standard library,
so the runtime may check the generated code's hash without sympy.
"""
