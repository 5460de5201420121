"""Campaign results load back (lspump.results protocol): the store folder, a CampaignResult's
document with its table (NaN and missing values as the store has them) or without it (read
from the store it names), a CampaignRun's document, the Parquet table with its document,
and damaged documents or a changed store refused with an error naming what is wrong."""

import dataclasses
import json
import shutil

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from lspump.campaign import parse_spec, run_campaign
from lspump.campaign.engine import CampaignRun
from lspump.campaign.result import CampaignResult
from lspump.errors import LspumpError
from lspump.io import json_text
from lspump.results import load_result, result_from_dict, result_metadata

SPEC = """[campaign]
name = "loading"
params = "thesis-scenario2"
sampler = "montecarlo"
n = 8
seed = 4
chunk_size = 4
levels = ["eig", "df", "sim"]
[tolerance]
K_AG = { dist = "normal", rel_sd = 0.1 }
k_spool = { dist = "uniform", rel_half_width = 0.05 }
[sim]
fraction = 0.5
t_end = 0.2
"""


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    d = tmp_path_factory.mktemp("c") / "store"
    run = run_campaign(parse_spec(SPEC), d, engine="serial")
    return d, run


def _doc(r, **kw):
    return json.loads(json_text(r.to_dict(**kw)))


def test_store_folder_loads_as_a_full_result(store, bit_identical):
    d, run = store
    res = load_result(d)
    assert isinstance(res, CampaignResult) and res.status["complete"]
    assert len(res.frame) == run.n_designs == 8
    assert res.spec == run.spec and res.spec.text == run.spec.text
    # the sim level ran on a part of the designs: the others have no simulation (NaN)
    done = res.frame["sim_done"].to_numpy(bool)
    assert done.sum() == res.status["levels"]["sim"]["done"] and 0 < done.sum() < 8
    amp = res.frame["sim_amplitude"].to_numpy(float)
    assert np.isnan(amp[~done]).all() and np.isfinite(amp[done]).all()
    back = result_from_dict(_doc(res))
    bit_identical(back.frame, res.frame)
    assert back.summary() == res.summary() and back.to_dict() == res.to_dict()


def test_report_document_reads_its_table_from_the_store(store, bit_identical, tmp_path):
    d, _ = store
    res = load_result(d)
    doc = _doc(res, series=False)
    assert "frame" not in doc
    bit_identical(CampaignResult.from_dict(doc).frame, res.frame)
    # a store that lost a chunk since no longer holds the document's designs
    moved = tmp_path / "store"
    shutil.copytree(d, moved)
    next(iter(sorted((moved / "results").glob("chunk-*.parquet")))).unlink()
    with pytest.raises(LspumpError, match="holds 4 finished designs, the document 8"):
        CampaignResult.from_dict({**doc, "store": str(moved)})


def test_campaign_run_document_loads_back(store):
    _, run = store
    back = result_from_dict(_doc(run))
    assert isinstance(back, CampaignRun)
    assert back.spec == run.spec and back.spec.spec_hash == run.spec.spec_hash
    assert (back.n_computed, back.n_reused, back.complete) == (8, 0, True)
    assert back.summary() == run.summary() and back.to_frame().equals(run.to_frame())


def test_table_with_its_document(store, tmp_path, bit_identical):
    d, _ = store
    # the document names a store that does not exist: the table holds the results
    res = dataclasses.replace(load_result(d), store=tmp_path / "nowhere")
    table = pa.Table.from_pandas(res.to_frame(), preserve_index=False)
    meta = {**(table.schema.metadata or {}), **result_metadata(res)}
    p = tmp_path / "campaign.parquet"
    pq.write_table(table.replace_schema_metadata(meta), p)
    back = load_result(p)
    assert back.store == tmp_path / "nowhere" and not back.store.exists()
    bit_identical(back.frame, res.frame)
    assert back.summary() == res.summary()


def test_damaged_documents_are_refused(store):
    d, run = store
    res = load_result(d)
    doc = _doc(res)
    with pytest.raises(LspumpError, match="spec hashes to"):
        result_from_dict({**doc, "spec_hash": "0" * 64})
    no_spec = {k: v for k, v in doc.items() if k != "spec"}
    with pytest.raises(LspumpError, match="CampaignResult document without its campaign spec"):
        result_from_dict(no_spec)
    short = json.loads(json.dumps(doc))
    short["frame"].pop("max_real")
    with pytest.raises(LspumpError, match="results table lacks the column.*max_real"):
        result_from_dict(short)
    rd = _doc(run)
    rd["fields"].pop("n_computed")
    with pytest.raises(LspumpError, match="CampaignRun"):
        result_from_dict(rd)


def test_saltelli_campaign_loads_back_with_its_indices(tmp_path):
    """A complete Saltelli design: the loaded result computes the same Sobol indices (typed
    blocks) from its table, and the report document lists them as before."""
    spec = parse_spec(
        '[campaign]\nparams = "thesis"\nsampler = "saltelli"\nn = 8\nseed = 1\n'
        'levels = ["eig"]\n[vary]\nK_AG = { low = 5.0, high = 15.0 }\n'
        "area_factor_control = { low = 0.3, high = 1.0 }\n"
    )
    run_campaign(spec, tmp_path / "s", engine="serial")
    res = load_result(tmp_path / "s")
    (block,) = res.sobol
    assert block.output == "max_real" and block.keys == ("K_AG", "area_factor_control")
    assert len(block.S1) == len(block.ST) == 2 and block.error is None
    back = result_from_dict(_doc(res))
    assert back.sobol == res.sobol and back.summary() == res.summary()
    d = _doc(res, series=False)
    assert set(d["sobol"][0]) == {"output", "method", "keys", "S1", "S1_conf", "ST", "ST_conf"}
    assert d["sobol"][0]["ST"] == list(block.ST)
