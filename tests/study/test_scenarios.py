"""The Ch. 6 study chain and its report."""






def test_study_and_report(tmp_path):
    from lspump.report.study import write_report
    from lspump.study.scenarios import run_study

    st = run_study("scenario1", t_end=1.0)
    d = st.to_dict()
    assert d["parameter_set"] == "thesis" and len(d["cases"]) == 2
    assert all(c["analysis"]["intersections"] == [] for c in d["cases"])
    out = write_report(st, tmp_path / "s1.html")
    text = out.read_text()
    assert text.count("data:image/png;base64,") >= 8 and "http" not in text.split("<body>")[1]
    assert "no intersection" in text or "(none)" in text
