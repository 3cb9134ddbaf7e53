# Ablation: k-means on [p, w_n·n]; clusters are split to be connected in E_c.
plugin: kmeans
n_clusters: 24
w_n: 0.1             # normal weight [m]
n_init: 10
random_state: 0
