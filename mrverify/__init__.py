"""mrverify: certify multi-rate safety controllers (tube MPC + CLF-CBF QP).

Floors, bottom up: ``errors`` (and the utilities ``io``, ``progress``);
``design`` and ``sets``; ``tube``; ``control``, ``certify``, ``format``; ``loop``,
``check``; ``falsify``, ``testing``, ``studies``, ``plots``; ``commands`` and ``cli``.
"""

__version__ = "0.1.0"
