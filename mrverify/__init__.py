"""mrverify: certify multi-rate safety controllers (tube MPC + CLF-CBF QP).

Floors, bottom up: ``design`` and ``sets``; ``tube``; ``control``; ``loop``;
``pipeline``, ``plots``; ``commands`` and ``cli``.
"""

__version__ = "0.1.0"
