"""The ground floor: the error family, input checks, the integer codes of compiled code, where
numba caches what it compiles, and the lazy names of a package.  Imports nothing of the other
layers."""
