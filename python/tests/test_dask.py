"""The way to scale out: dask.distributed maps navfield over workers (here a two-worker
LocalCluster; the same code runs on a Slurm or Kubernetes cluster through dask-jobqueue or
dask-kubernetes), and the combined result equals the one-process result."""

import numpy as np
import pytest

import navfield

distributed = pytest.importorskip("distributed")

PLAN = dict(m=[2, 4], k=[20], trials=4, fields=["navigation", "corrected"], seed=5, backend="cpu")


@pytest.fixture(scope="module")
def client():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        with distributed.Client(cluster) as c:
            yield c


def test_sweep_shards_on_workers_merge_to_the_single_process_sweep(client):
    n = 4
    futures = client.map(lambda i: navfield.sweep(shard=(i, n), **PLAN), range(n))
    merged = navfield.merge_sweeps(client.gather(futures))
    local = navfield.sweep(**PLAN)
    for name in local.trials:
        np.testing.assert_array_equal(merged.trials[name], local.trials[name])
    for name in local.summary:
        np.testing.assert_array_equal(merged.summary[name], local.summary[name])


def test_a_family_of_basin_maps_on_workers(client):
    world = navfield.World.random(4, 11)
    ks = [5.0, 10.0, 20.0]

    def labels(k):
        return navfield.basin(world, field="navigation", k=k, res=24, backend="cpu").labels

    remote = client.gather(client.map(labels, ks))
    assert len({w for w in client.scheduler_info()["workers"]}) == 2
    for k, got in zip(ks, remote):
        np.testing.assert_array_equal(got, labels(k))
