#!/usr/bin/env python3
"""Run an hssv campaign on a Dask distributed cluster: one task per shard, merged into the table.

Each shard is `hssv campaign FILE --shard I/N` (the campaign's deterministic share: the flights
with number % N == I - 1), run by a Dask worker in a scratch folder; the worker returns the shard's
table text, the driver writes the shards to OUT/shards/ and merges them with
`hssv campaign FILE --merge OUT/shards`, which checks that every flight is there exactly once and
writes the same bytes as a single local run (plus the schema, summary and plots).

    # a LocalCluster on this machine (default: one worker per core, one thread each)
    .venv/bin/python scripts/campaign_dask.py examples/campaigns/quick.toml
    # an existing cluster: its scheduler's address
    .venv/bin/python scripts/campaign_dask.py examples/campaigns/envelope.toml \
        --scheduler tcp://10.0.0.5:8786 --shards 64

The workers run the hssv binary and the FMUs at the paths given (default: this checkout's
target/release/hssv and target/fmu/): on a cluster put the checkout on a shared file system, or in
the workers' container image at the same path. The campaign file is sent to the workers as text,
so it need not be on their file system (scenario files it names must be).

It prints a JSON line with the timings: the wall time; the time inside the shards (hssv's own
flight time, and the process around it: start, FMU loading, files); the Dask overhead per shard,
(workers x wall - time inside the shards) / shards, an upper bound that also counts workers idle at
the end; and the smallest submit-to-result time less the shard's own time (the pure round trip).
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time
import tomllib

ROOT = pathlib.Path(__file__).resolve().parents[1]


def run_shard(hssv, campaign_text, campaign_name, campaign_dir, shard, shards, jobs, plant, controller):
    """One shard on a worker: hssv in a scratch folder; returns the table text and timings."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="hssv-shard-") as tmp:
        # The campaign file beside its original name so that relative scenario paths and the
        # campaign's default name (its file stem) stay what they are.
        path = pathlib.Path(campaign_dir) / campaign_name
        if not path.is_file() or path.read_text() != campaign_text:
            path = pathlib.Path(tmp) / campaign_name
            path.write_text(campaign_text)
        out = pathlib.Path(tmp) / "out"
        cmd = [
            hssv, "campaign", str(path), "--shard", f"{shard}/{shards}", "--jobs", str(jobs),
            "--quiet", "--out", str(out), "--plant", plant, "--controller", controller,
        ]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"shard {shard}/{shards} failed: {' '.join(cmd)}\n{proc.stderr}")
        table = (out / "shards" / f"table.shard-{shard}-of-{shards}.csv").read_text()
        manifest = json.loads((out / "shards" / f"table.shard-{shard}-of-{shards}.json").read_text())
    return {
        "shard": shard,
        "table": table,
        "flight_seconds": manifest["seconds"],
        "process_seconds": time.perf_counter() - t0,
        "rows": manifest["rows"],
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("campaign", type=pathlib.Path, help="the campaign TOML file")
    ap.add_argument("--scheduler", help="address of a running Dask scheduler [default: start a LocalCluster]")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                    help="LocalCluster workers [default: the number of cores]")
    ap.add_argument("--shards", type=int, help="number of shards [default: 2 per worker]")
    ap.add_argument("--jobs", type=int, default=1, help="hssv --jobs inside each shard [default: 1]")
    ap.add_argument("--out", type=pathlib.Path, help="output folder [default: out/<campaign name>]")
    ap.add_argument("--hssv", default=str(ROOT / "target" / "release" / "hssv"), help="the hssv binary")
    ap.add_argument("--plant", default=str(ROOT / "target" / "fmu" / "HssvPlant.fmu"))
    ap.add_argument("--controller", default=str(ROOT / "target" / "fmu" / "HssvLpvController.fmu"))
    ap.add_argument("--no-plots", action="store_true", help="merge without heat maps and histograms")
    args = ap.parse_args(argv)

    from dask.distributed import Client, LocalCluster, as_completed

    campaign = args.campaign.resolve()
    text = campaign.read_text()
    cluster = None
    if args.scheduler:
        client = Client(args.scheduler)
    else:
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        workers = max(1, len(client.scheduler_info()["workers"]))
        shards = args.shards or 2 * workers
        t0 = time.perf_counter()
        futures = {}
        for i in range(1, shards + 1):
            futures[i] = (time.perf_counter(), client.submit(
                run_shard, args.hssv, text, campaign.name, str(campaign.parent), i, shards, args.jobs,
                args.plant, args.controller, key=f"hssv-shard-{i}-of-{shards}-{os.getpid()}", pure=False))
        results = []
        roundtrip = []
        submitted = {f.key: (i, t) for i, (t, f) in futures.items()}
        for fut in as_completed([f for _, f in futures.values()]):
            r = fut.result()
            results.append(r)
            roundtrip.append(time.perf_counter() - submitted[fut.key][1])
        wall = time.perf_counter() - t0
    finally:
        client.close()
        if cluster is not None:
            cluster.close()

    # The merge: written where a local run writes, by hssv itself (one merge code).
    out = args.out
    if out is None:
        out = pathlib.Path("out") / tomllib.loads(text).get("name", campaign.stem)
    shard_dir = out / "shards"
    shard_dir.mkdir(parents=True, exist_ok=True)
    for old in shard_dir.glob("table.shard-*.csv"):
        old.unlink()
    for r in results:
        (shard_dir / f"table.shard-{r['shard']}-of-{shards}.csv").write_text(r["table"])
    cmd = [args.hssv, "campaign", str(campaign), "--merge", str(shard_dir), "--out", str(out),
           "--plant", args.plant, "--controller", args.controller]
    if args.no_plots:
        cmd.append("--no-plots")
    merged = subprocess.run(cmd, capture_output=True, text=True)
    sys.stdout.write(merged.stdout)
    if merged.returncode != 0:
        sys.stderr.write(merged.stderr)
        return merged.returncode
    inside = sum(r["process_seconds"] for r in results)
    flights = sum(r["flight_seconds"] for r in results)
    overhead = [rt - r["process_seconds"] for rt, r in zip(roundtrip, results)]
    timing = {
        "shards": shards,
        "workers": workers,
        "rows": sum(r["rows"] for r in results),
        "wall_seconds": round(wall, 3),
        "shard_process_seconds": round(inside, 3),
        "shard_flight_seconds": round(flights, 3),
        "process_overhead_per_shard_seconds": round((inside - flights) / shards, 4),
        "dask_overhead_per_shard_seconds": round((workers * wall - inside) / shards, 4),
        "min_roundtrip_overhead_seconds": round(min(overhead), 4),
    }
    print(json.dumps(timing))
    return 0


if __name__ == "__main__":
    sys.exit(main())
