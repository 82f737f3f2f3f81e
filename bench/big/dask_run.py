#!/usr/bin/env python3
"""Reconstructs a campaign on a Dask LocalCluster of two worker processes, for
bench/big.sh: `rangefuse.distributed.reconstruct` with the defaults and a memory
budget, then prints what it returned (tiles, reuse, mesh size) and the time.

    python bench/big/dask_run.py scans.conf out.ply 2GB
"""

import sys
import time


def main():
    if len(sys.argv) != 4:
        sys.exit("usage: dask_run.py INPUT OUTPUT MEMORY_LIMIT")
    src, out, limit = sys.argv[1:]
    from distributed import Client, LocalCluster

    import rangefuse.distributed

    # One thread per worker process: two processes share the two cores.
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True) as cluster:
        with Client(cluster) as client:
            t = time.perf_counter()
            r = rangefuse.distributed.reconstruct(
                [src], out, client, memory_limit=limit, work_dir=out + ".work"
            )
            wall = time.perf_counter() - t
    print(
        f"{out}: {r['vertices']:,} vertices, {r['triangles']:,} triangles from "
        f"{r['tiles']} tiles ({r['reused']} reused) in {wall:.1f} s on 2 Dask workers"
    )


if __name__ == "__main__":
    main()
