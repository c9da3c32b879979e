"""Drawing queries over a collision checker: which configurations the arm can reach
(:mod:`~kgp.sampling.reachability`) and task-like ends (:mod:`~kgp.sampling.task_queries`).
"""
