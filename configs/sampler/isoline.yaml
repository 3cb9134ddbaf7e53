# Isoline sampler (paper III-A a): points at spacing h along geodesic isolines φ = j·h_iso.
# The paper uses h = h_iso = r_t = 0.05 m. On our B-series blade (both faces of one blade as
# one surface) h = 0.05 m gives far fewer points than the paper's Test 1a (148 on one blade);
# see the comment on spacing_m for the value that gives the paper's order.
plugin: isoline
spacing_m: 0.05            # h [m] along each isoline (paper: r_t); PAPER_ORDER_NOTE
isoline_spacing_m: null    # φ step between isolines [m]; null = spacing_m
refine_edge_factor: 0.25   # heat-method mesh: max edge = 0.25·min(h, h_iso)
heat_t_coef: 1.0           # potpourri3d heat-method time step factor
min_separation_factor: 0.5 # no two same-side points closer than 0.5·h
include_root: true         # sample the root isoline φ = 0 as the paper does
