"""Sphinx configuration of the API reference (``make docs``; warnings are errors)."""
from importlib import metadata

project = "stewart-sim"
author = "The stewart-sim authors"
copyright = "2026, the stewart-sim authors"
release = metadata.version("stewart-sim")
extensions = ["sphinx.ext.autodoc", "sphinx.ext.napoleon"]
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": True}
nitpicky = False
html_theme = "alabaster"
exclude_patterns = ["_build"]
suppress_warnings = ["autodoc.import_object"]
