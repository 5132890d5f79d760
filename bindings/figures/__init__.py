"""The figures (matplotlib, the studies extra): drawing.py (what every figure draws with) and
walk.py (one walk's Figs. 11-16, its animation, the comparison across gains)."""
