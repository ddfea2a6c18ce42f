"""Low-level controllers: the CLF-CBF QP (closed form for one input, OSQP for several).

What a low level declares and offers to the closed loop and the falsifier is
:mod:`mrverify.control.low_level.protocol`.
"""
