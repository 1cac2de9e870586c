"""Physics and strategy of sensorless maglev takeoff and landing (Lu & Ruan 2017).

Pure functions on numpy/scipy: no FMI, no files, no printing. The stepping path's arithmetic
does not depend on the CPU's run-time dispatch (the rule and the safe numpy kernels:
maglev.fixedla).
"""
