"""Connectivity family: the point adjacency E_c (paper III-A b)."""
