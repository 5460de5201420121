"""The test-bed results load back (lspump.results protocol): a run, its prediction and a
validation from their JSON documents (time series bit for bit), a run and a prediction from
a Parquet table plus its document, a run without flow, NaN kept, the report of ``validate
--json`` and damaged documents refused with an error naming the type."""

import dataclasses
import json

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from lspump.errors import LspumpError
from lspump.io import json_text
from lspump.model.sets import load_set
from lspump.results import load_result, result_from_dict, result_metadata
from lspump.testbed import data, metrics, simulation, synthetic
from lspump.testbed.metrics import ValidationResult, ValidationSet


def _doc(r, **kw):
    return json.loads(json_text(r.to_dict(**kw)))


def _same(a, b):
    return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b, equal_nan=True)


@pytest.fixture(scope="module")
def run():
    return data.load_test_data(synthetic.synthetic_path()).slice(28.0, 32.0)


@pytest.fixture(scope="module")
def validation(run):
    return metrics.validate(load_set("table2"), run)


def _parquet(r, path):
    table = pa.Table.from_pandas(r.to_frame(), preserve_index=False)
    meta = {**(table.schema.metadata or {}), **result_metadata(r)}
    pq.write_table(table.replace_schema_metadata(meta), path)
    return path


def test_validation_loads_back_with_its_run_and_prediction(validation):
    back = result_from_dict(_doc(validation))
    assert isinstance(back, ValidationResult)
    for a, b in (
        (validation.data.t, back.data.t),
        (validation.data.discharge_pressure, back.data.discharge_pressure),
        (validation.sim.discharge_pressure, back.sim.discharge_pressure),
        (validation.sim.states, back.sim.states),
        (validation.rmse_sets, back.rmse_sets),
    ):
        assert _same(a, b)
    # the numbers recomputed from the loaded series are the original's (Eq. 25)
    assert back.rmse_total == validation.rmse_total
    assert back.sets() == validation.sets() and all(
        isinstance(s, ValidationSet) for s in back.sets()
    )
    assert back.param_set == validation.param_set
    fa, fb = back.fft(1), validation.fft(1)
    assert all(np.array_equal(x, y) for x, y in zip(fa, fb))


def test_validate_report_has_no_series_and_says_so(validation):
    d = _doc(validation, series=False)
    assert "fields" not in d and {"sets", "summary", "rmse_total_pa"} <= set(d)
    with pytest.raises(LspumpError, match="ValidationResult document without its run"):
        result_from_dict(d)


def test_run_and_prediction_from_their_parquet_tables(run, validation, tmp_path):
    for r in (run, validation.sim):
        p = _parquet(r, tmp_path / f"{type(r).__name__}.parquet")
        meta = json.loads(pq.read_schema(p).metadata[b"lspump.result"])
        assert "fields" not in meta and "table_fields" in meta  # the table holds the series
        back = load_result(p)
        assert type(back) is type(r) and back.to_dict() == r.to_dict()
        assert back.summary() == r.summary()
    assert load_result(tmp_path / "TestData.parquet").meta == run.meta


def test_a_run_without_flow_and_with_nan(run, tmp_path):
    """No flow column: the table has none and the run loads with ``flow`` None; a NaN in a
    pressure is kept as NaN through the JSON document (not turned into 0 or dropped)."""
    lp = run.load_pressure.copy()
    lp[3] = np.nan
    r = dataclasses.replace(run, flow=None, load_pressure=lp)
    back = data.TestData.from_dict(_doc(r))
    assert back.flow is None and np.isnan(back.load_pressure[3])
    assert _same(back.load_pressure, lp) and not back.to_dict()["has_flow"]
    tb = load_result(_parquet(r, tmp_path / "noflow.parquet"))
    assert tb.flow is None and _same(tb.load_pressure, lp)


def test_table_without_a_column_is_refused(validation, tmp_path):
    sim = validation.sim
    frame = sim.to_frame().drop(columns=["pump_flow [m^3/s]"])
    with pytest.raises(
        LspumpError, match=r"TestSimulation table without the column\(s\) pump_flow"
    ):
        simulation.TestSimulation.from_frame(frame, _doc(sim, series=False))


@pytest.mark.parametrize(
    "what, damage, message",
    [
        ("TestData", lambda f: f.pop("discharge_pressure"), "TestData"),
        ("TestData", lambda f: f.update(t=[0.0, 1.0]), "damaged TestData document"),
        ("TestSimulation", lambda f: f.pop("info"), "TestSimulation"),
        ("TestSimulation", lambda f: f.update(flow=[1.0]), "damaged TestSimulation document"),
        ("ValidationResult", lambda f: f.pop("set_points"), "ValidationResult"),
    ],
)
def test_damaged_document_names_the_type(validation, what, damage, message):
    r = {"TestData": validation.data, "TestSimulation": validation.sim}.get(what, validation)
    d = _doc(r)
    damage(d["fields"])
    with pytest.raises(LspumpError, match=message):
        result_from_dict(d)
