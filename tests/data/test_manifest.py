"""The reference data is complete, intact and says where it came from."""

from __future__ import annotations

import gzip
import hashlib

import pytest

from tests.data import published

FILES = published.manifest()["files"]


def _original_bytes(rel: str) -> bytes:
    raw = (published.PUBLISHED / rel).read_bytes()
    return gzip.decompress(raw) if rel.endswith(".gz") else raw


@pytest.mark.parametrize("rel", sorted(FILES))
def test_each_file_matches_its_recorded_hash_and_origin(rel):
    entry = FILES[rel]
    assert hashlib.sha256(_original_bytes(rel)).hexdigest() == entry["sha256"]
    assert entry["origin"] == "published-code/" + rel.removesuffix(".gz")
    assert entry["what"]


def test_every_stored_file_is_in_the_manifest():
    on_disk = {p.relative_to(published.PUBLISHED).as_posix()
               for p in published.PUBLISHED.rglob("*") if p.is_file()}
    assert on_disk == set(FILES)


def test_known_values():
    """Spot checks against numbers printed in the reference README and the paper."""
    assert published.parameter(0.5, "K").tolist() == [0.0, -7.3989, -10.435, -3.7039]
    assert published.parameter(0.1, "CLF_CBF_parameters").tolist() == [0.2, 0.1, 0.01, 0.1]
    x = published.stored("xcl_dt_mpc_0.5_lowLevelUsed_1")
    assert x.shape == (4, 10002) and x[:, 0].tolist() == [-1.0, 0.0, 0.0, 0.0]
    assert published.stored("ucl_mpc_dt_mpc_0.5_lowLevelUsed_0")[0] == -3.59977


def test_unknown_name_is_refused():
    with pytest.raises(KeyError, match="not in"):
        published.path("storedData/time_0.5_lowLevelUsed_1")
