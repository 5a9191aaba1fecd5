"""Experiments on the model and cascade: the step experiment of `mavquad sim`, the paper's
experiment (Fig. 3.7, 3.8) and its report, the gain tuner, step-response metrics.

Imports sim/, io/ and host/ (the step experiment runs on a clock and the scheduler).
"""
