"""Figures: a run's figures (``plots``), the analyses' figures (``figures``) and the 3-D
animation of a run (``animation``).  Matplotlib's Agg canvas: no display is needed."""
