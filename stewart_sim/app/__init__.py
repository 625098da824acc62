"""The application: TOML run files to typed objects (``config``), the paper's experiments and
TOML runs with their files (``runs``), the analyses' commands (``commands``), sweeps
(``sweep``) and the command line (``cli``)."""
