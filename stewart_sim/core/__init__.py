"""The ground floor: the error family, input checks, the integer codes of compiled code, and
where numba caches what it compiles.  Imports nothing of the other layers."""
