"""The benchmark stage: every planner on the same problems, validated, timed, reported.

``problems`` picks the problems (an oracle dataset's test split, or fresh
seeded ones), ``protocol`` runs one planner row on one problem (the paper's
margin protocol for RRT* and BFMT*), ``runner`` spreads problems over worker
processes and resumes, ``report`` and ``ompldb`` write what came out.
"""
