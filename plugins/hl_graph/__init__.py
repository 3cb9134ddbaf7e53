"""hl_graph family: the HL-GTSP of eq. (6) (paper III-C)."""
