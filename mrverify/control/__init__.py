"""Controllers: planners (``planner/``), low levels (``low_level/``) and the registry.

Each room has its protocol (:mod:`mrverify.control.planner.protocol`,
:mod:`mrverify.control.low_level.protocol`); :mod:`mrverify.control.registry` maps a
strategy name to a planner and a low level. The closed loop and the falsifier use
what these protocols declare, never a class or a strategy name.
"""
