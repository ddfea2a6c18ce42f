"""The one place that opens Dask clients."""

import pytest

from mrverify.errors import BadInput
from mrverify.parallel import dask_client, dask_installed

needs_dask = pytest.mark.skipif(not dask_installed(), reason="extra 'dask' not installed")


@needs_dask
@pytest.mark.parametrize("address", ["local:0", "local:x", "local:-1"])
def test_bad_local_cluster_size_is_bad_input(address):
    with pytest.raises(BadInput, match="local:N"), dask_client(address):
        pass


@needs_dask
def test_local_cluster_runs_and_closes():
    with dask_client("local:1") as client:
        assert client.submit(pow, 2, 10).result() == 1024
    assert client.status == "closed"
