"""Clusterer family: clusters C, exemplars, exemplar adjacency E_C and components κ (paper III-A c)."""
