"""`cosim validate`: the paper's results reproduced through the FMUs and the master.

Kept apart from cosim/ (the generic master, which knows no maglev physics): this package
knows the paper, runs its cases as scenarios, and compares with src/maglev's equations.
"""
