"""What the network, its training and the repair share: the graph constructor
(:mod:`~kgp.learning.graph`), the named architectures (:mod:`~kgp.learning.archs`, torch-free),
differentiable distances and the clearance penalty (:mod:`~kgp.learning.distances`,
:mod:`~kgp.learning.clearance`).
"""
