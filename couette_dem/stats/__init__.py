"""Statistics of a series: distribution fits, autocorrelation and effective sample size, the shape
decision between log-normal and Gaussian.
"""
