"""The flow: singularity kernels, the panel solve with the Basu-Hancock wake panel, the wake, Eq.
5 loads.
"""
