"""SSP 1.0 (System Structure and Parameterization) packages: a checked scenario exported as an
.ssp (export.py), an .ssp read as a scenario (read.py), the names both write and read
(format.py)."""
