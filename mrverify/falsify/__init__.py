"""Attack Properties 1-4: robustness margins, falsification campaigns, counterexamples, replay.

Everything here runs simulations: what it finds is evidence (a violation it
reports replays), never a proof that a property holds.
"""
