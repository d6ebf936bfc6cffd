"""--scheduler: the cohort on a local Dask cluster with real worker processes gives the same
results as this process."""
import json

import pytest

distributed = pytest.importorskip("distributed")

from cosim.clinical.config import Config  # noqa: E402
from cosim.clinical.runner import run_cohort, run_subject_task  # noqa: E402


def test_dask_cluster_runs_subjects_like_local(bundled, tmp_path):
    cohort = type(bundled)(bundled.source, bundled.subjects[5:7], {}, bundled.synthetic)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        run = run_cohort(cohort, tmp_path / "out", Config(), scheduler=cluster.scheduler_address)
        pids = {r["pid"] for r in run.records.values()}
    assert run.engine == "dask" and run.workers == 2 and run.computed == 2
    import os
    assert os.getpid() not in pids
    local = run_subject_task(cohort.subjects[0], Config())
    remote = json.loads((tmp_path / "out" / "subjects" / "SYN06.json").read_text())
    for key in ("beta", "R_p", "R_d", "R_ha", "R_pv", "R_l"):
        assert remote["identifiable"][key] == pytest.approx(local["identifiable"][key], rel=1e-12)
