"""``kgp view``: a workspace, the robot's collision shapes and a motion in the browser.

A later stage than the planner and the trajectory: it reads their files, nothing imports it but the CLI.
:mod:`kgp.viewer.scene` computes what is drawn (numpy only: tested without a browser);
:mod:`kgp.viewer.server` serves it with viser (the optional ``view`` extra, imported only here).
"""
