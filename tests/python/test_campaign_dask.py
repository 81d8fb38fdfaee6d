"""The Dask driver (scripts/campaign_dask.py): the quick campaign mapped shard by shard over a
LocalCluster with 2 workers gives a table identical, byte for byte, to the local run
(`hssv campaign --jobs 2`). Prints the Dask overhead per shard (`pytest -s` shows it).

Run after `cargo run --release -p fmu-build` and `cargo build --release --bin hssv`:
    .venv/bin/python -m pytest -s tests/python/test_campaign_dask.py
"""

import importlib.util
import json
import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parents[2]
HSSV = ROOT / "target" / "release" / "hssv"
QUICK = ROOT / "examples" / "campaigns" / "quick.toml"

spec = importlib.util.spec_from_file_location("campaign_dask", ROOT / "scripts" / "campaign_dask.py")
campaign_dask = importlib.util.module_from_spec(spec)
spec.loader.exec_module(campaign_dask)


def test_local_cluster_reproduces_the_local_table(tmp_path, capsys):
    assert HSSV.exists(), "build the CLI first: cargo build --release --bin hssv"
    local = tmp_path / "local"
    subprocess.run([str(HSSV), "campaign", str(QUICK), "--jobs", "2", "--quiet", "--no-plots",
                    "--out", str(local)], check=True, capture_output=True)
    dask_out = tmp_path / "dask"
    rc = campaign_dask.main([str(QUICK), "--workers", "2", "--shards", "5", "--out", str(dask_out),
                             "--no-plots"])
    assert rc == 0
    printed = capsys.readouterr().out
    timing = json.loads(printed.strip().splitlines()[-1])
    local_table = (local / "table.csv").read_bytes()
    assert (dask_out / "table.csv").read_bytes() == local_table
    assert (dask_out / "summary.json").read_bytes() == (local / "summary.json").read_bytes()
    assert timing["rows"] == len(local_table.splitlines()) - 1
    assert len(list((dask_out / "shards").glob("table.shard-*-of-5.csv"))) == 5
    with capsys.disabled():
        print(f"\nDask LocalCluster, 2 workers, 5 shards of the quick campaign: {json.dumps(timing)}")
