"""Shared foundations: errors, units, validated specs, result containers, threading.

:mod:`~rotorlab.core.errors` (error types, message shape), :mod:`~rotorlab.core.units`
(unit conversion), :mod:`~rotorlab.core.spec` (frozen validated specs), :mod:`~rotorlab.core.result`
(result base; the rotorlab version a file was written by and its compatibility),
:mod:`~rotorlab.core.threads` (BLAS threads), :mod:`~rotorlab.core.budget`
(cost of a request before it runs: memory, time, the ``--yes`` policy),
:mod:`~rotorlab.core.interrupt` (Ctrl-C safe around compiled kernels, what is kept) and
:mod:`~rotorlab.core.progress` (stage log lines, progress bars on a terminal).
"""
