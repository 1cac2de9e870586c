"""Physics and strategy of sensorless maglev takeoff and landing (Lu & Ruan 2017).

Pure functions on numpy/scipy: no FMI, no files, no printing.
"""
