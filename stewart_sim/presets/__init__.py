"""Machines and motions that come from a source: the paper's tables, parameters and
experiments (``paper``)."""

from . import paper

__all__ = ["paper"]
