"""Offline evaluation and tuning: the batched closed loop, the eq. 6.46 objective and PSO.

Built on the simulator and the controllers' cores; never loaded by a flight node.
"""
