"""ll_graph family: the LL-GTSP of eq. (7) (paper III-D)."""
