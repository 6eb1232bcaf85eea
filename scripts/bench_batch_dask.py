"""attn.batch on a Dask LocalCluster: python3 scripts/bench_batch_dask.py MANIFEST OUT [WORKERS]

Prints the wall time of the batch, the cluster's start left out (scripts/bench_batch.sh).
Each worker is one process of one thread; ATTN_NUM_THREADS=1 gives each one core.
"""

import sys
import time

import attn
from distributed import Client, LocalCluster

if __name__ == "__main__":
    manifest, out = sys.argv[1], sys.argv[2]
    workers = int(sys.argv[3]) if len(sys.argv) > 3 else 2
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            start = time.perf_counter()
            rows = attn.batch(manifest, out, options=["--no-viz", "--no-pictures"], client=client, force=True)
            elapsed = time.perf_counter() - start
    failed = [r["id"] for r in rows if r["status"] == "failed"]
    print(f"{elapsed:.2f} {len(rows)} {len(failed)}")
