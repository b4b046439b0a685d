"""The Dask campaign example, on a local cluster: the trials it gathers
are the ones ``simulate_trial`` flies in this process."""

import importlib.util
import pathlib

import dynamic_landing as dl

EXAMPLE = pathlib.Path(__file__).parents[1] / "examples" / "dask_campaign.py"
SPEC = {"paper": True, "no_deadline": True}


def load_example():
    spec = importlib.util.spec_from_file_location("dask_campaign", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_a_campaign_on_a_local_cluster_matches_the_trials_flown_here(tmp_path):
    example = load_example()
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster:
        with Client(cluster) as client:
            records = example.fly(client, range(5, 8), SPEC)
    assert [r["seed"] for r in records] == [5, 6, 7]
    assert records == [dl.simulate_trial(s, SPEC) for s in range(5, 8)]
    s = example.summary(records)
    assert s["trials"] == 3 and s["landed"] == sum(r["landed"] for r in records)
