"""Connector library: f_lin (eq. 4), f_S (eq. 5), edge classes and constants B, parallel checks."""
