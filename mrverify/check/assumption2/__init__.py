"""The checker's Assumption 2 core: the condition re-derived from the design, arb tapes, trees, SOS.

Nothing here is shared with the generator (``mrverify.certify.assumption2``); see ``SPEC.md``
beside this file.
"""
