"""A Monte Carlo campaign of simulated landings fanned out on Dask.

Each trial is one call of ``dynamic_landing.simulate_trial(seed, spec)``:
the scenario drawn from the seed, flown by the Rust simulator (the GIL
released) and judged as the ``monte_carlo`` example judges it, so the
figures here are that example's for the same seeds and flags. Dask does the
fanning out, the retries and the dashboard; run on a local cluster here,
the same code runs on any Dask cluster (``--scheduler ADDRESS``).

Run: ``python landing/python/examples/dask_campaign.py --trials 40
[--seed 1] [--workers 2] [--spec '{"paper": true}'] [--json out.json]``
(needs ``pip install "dask[distributed]"`` and the package).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys

from dask.distributed import Client, LocalCluster

import dynamic_landing as dl


def summary(records: list[dict]) -> dict:
    """Landed share, unsafe contacts and touchdown error, as ``monte_carlo`` prints them."""
    landed = [r for r in records if r["landed"]]
    errors = [r["touchdown_error_m"] for r in landed if r["touchdown_error_m"] is not None]
    outcomes: dict[str, int] = {}
    for r in records:
        outcomes[r["outcome"]] = outcomes.get(r["outcome"], 0) + 1
    return {
        "trials": len(records),
        "landed": len(landed),
        "success_rate": len(landed) / max(len(records), 1),
        "unsafe": outcomes.get("unsafe", 0),
        "touchdown_error_mean_m": statistics.fmean(errors) if errors else None,
        "outcomes": outcomes,
    }


def fly(client: Client, seeds: range, spec: dict) -> list[dict]:
    """Every trial, in seed order."""
    futures = client.map(dl.simulate_trial, seeds, spec=spec, pure=True)
    return sorted(client.gather(futures), key=lambda r: r["seed"])


def main(argv: list[str]) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--trials", type=int, default=40)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--workers", type=int, default=2, help="local worker processes")
    p.add_argument("--scheduler", help="address of an existing Dask scheduler instead")
    p.add_argument("--spec", default='{"no_deadline": true}', help="trial spec, JSON")
    p.add_argument("--json", help="write the records and the summary here")
    a = p.parse_args(argv)
    spec = json.loads(a.spec)
    seeds = range(a.seed, a.seed + a.trials)
    if a.scheduler:
        with Client(a.scheduler) as client:
            records = fly(client, seeds, spec)
    else:
        # One thread per process: each trial holds a core for its whole flight.
        with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True) as cluster:
            with Client(cluster) as client:
                records = fly(client, seeds, spec)
    s = summary(records)
    for r in records:
        if not r["landed"]:
            print(f"  seed {r['seed']} {r['outcome']}: {r['scenario']} {r['faults']}")
    print(json.dumps(s, indent=2))
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"summary": s, "records": records}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
