"""Size limits of a certificate file, and of the design file it names (SPEC.md, "Limits").

A certificate comes from someone else. Every limit here keeps reading it bounded in
time and memory before anything else looks at it: the file as a whole (its size, its
nesting depth, its number of JSON values) is checked by the reader, and a breach is
**bad input (exit 2)**, the file "cannot be read as a certificate". The limits on
single keys (string lengths, array lengths, number of claims, Gram dimension, tree
nodes) are ``maxLength``/``maxItems``/``maxProperties`` in the JSON Schema files,
and a breach is a **rejected certificate (exit 3)** naming the key. A duplicated
object key is also a rejection (exit 3) naming the object's JSON path.

The numbers: the largest shipped certificate is 2.7 MB with 70,000 JSON values and
nesting depth 13; at the limits below, parsing takes about 2 s and 600 MB.
"""

from __future__ import annotations

__all__ = ["LIMITS"]

LIMITS = {
    "certificate_bytes": 64 * 1024 * 1024,   # the certificate file
    "design_bytes": 1_000_000,               # the design file (= mrverify.design's file_bytes)
    "depth": 64,                             # nesting of arrays and objects
    "values": 2_000_000,                     # JSON values, counted as commas plus [ and { outside strings
}
