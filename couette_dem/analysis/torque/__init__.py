"""Analysis of a torque trace: eq. 1, smoothing, the distribution and its shape, slips, the
friction law, stationarity; readers of measured recordings.
"""
