"""Files: run folders whose files appear together or not at all (``files``), the series formats
of a run (``series``), readers of input and result files (``readers``), the writer of every
analysis' result (``results``) and the MuJoCo export (``mjcf``)."""
