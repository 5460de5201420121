"""``lspump campaign run/status/report``, ``lspump sensitivity`` and ``lspump sweep`` (a quick
grid on the campaign engine)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Callable, List, Optional

import typer

from .._check import integer
from ..io import Outputs, check_output_path, text_writer
from .common import (
    JsonOpt,
    ParamsOpt,
    QuietOpt,
    SetOpt,
    SystemOpt,
    check_figure_file,
    cli_provenance,
    emit_json,
    figure_file,
    load_params,
    progress_bar,
    table_writer,
    user_errors,
)

__all__ = ["app", "run_cmd", "status_cmd", "report_cmd", "sensitivity_cmd", "sweep_cmd"]

app = typer.Typer(
    no_args_is_help=True,
    add_completion=False,
    rich_markup_mode=None,
    help="Design campaigns: screens and tolerance studies (resumable, on Dask).",
)

WorkersOpt = Annotated[
    Optional[int], typer.Option("--workers", help="local worker processes (default: one per core)")
]
SchedulerOpt = Annotated[
    Optional[str],
    typer.Option("--scheduler", help="address of an existing Dask scheduler (tcp://host:port)"),
]
EngineOpt = Annotated[str, typer.Option("--engine", help="dask | processes | serial")]
ConnectTimeoutOpt = Annotated[
    float,
    typer.Option("--connect-timeout", help="seconds to wait for the --scheduler to answer"),
]


def _check_scheduler(scheduler, connect_timeout) -> None:
    """--scheduler and --connect-timeout checked before anything is read or computed."""
    from .._check import real
    from ..campaign.engine import scheduler_address

    real(connect_timeout, "--connect-timeout", lo=0.0, hi=600.0, lo_open=True, unit="s")
    if scheduler is not None:
        scheduler_address(scheduler, "--scheduler")


class _Rate:
    """Progress with rate and ETA: 'campaign: 1200/10000 designs, 640/s'."""

    def __init__(self, cb, label: str):
        self.cb, self.label = cb, label
        self.t0 = time.monotonic()
        self.first: int | None = None

    def __call__(self, done: int, total: int) -> None:
        if self.cb is None:
            return
        if self.first is None:
            self.first = done
            self.t0 = time.monotonic()
        el = max(time.monotonic() - self.t0, 1e-9)
        rate = (done - self.first) / el
        eta = (total - done) / rate if rate > 0 else None
        desc = f"{self.label}: {done}/{total} designs, {rate:.0f}/s" + (
            f", ETA {eta:.0f} s" if eta is not None else ""
        )
        self.cb(done / total if total else 1.0, description=desc)


@app.command("run")
def run_cmd(
    spec: Annotated[Path, typer.Argument(help="campaign spec (.toml)")],
    store: Annotated[Path, typer.Option("--store", help="store folder (created or resumed)")],
    workers: WorkersOpt = None,
    scheduler: SchedulerOpt = None,
    engine: EngineOpt = "dask",
    connect_timeout: ConnectTimeoutOpt = 5.0,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """Run or resume a campaign: designs computed in chunks, each written to the store as it
    finishes; a re-run computes only what is missing."""
    from ..campaign.engine import run_campaign
    from ..campaign.spec import load_spec

    with user_errors():
        from .._check import choice
        from ..campaign.engine import ENGINES

        choice(engine, "--engine", ENGINES)
        if workers is not None:
            integer(workers, "--workers", lo=1, hi=1024)
        _check_scheduler(scheduler, connect_timeout)
        sp = load_spec(spec)  # a bad spec fails here: nothing computed, no store
        with progress_bar(
            "campaign", enabled=not (json_out or quiet), amount=sp.n_designs, unit="designs"
        ) as cb:
            res = run_campaign(
                sp,
                store,
                engine=engine,
                workers=workers,
                scheduler=scheduler,
                progress=_Rate(cb, "campaign") if cb else None,
                connect_timeout=connect_timeout,
            )
        if json_out:
            import dataclasses

            sim = dataclasses.asdict(sp.sim) if "sim" in sp.levels else None
            emit_json(res.to_dict(), cli_provenance(sp.base, sim))
            return
        typer.echo(res.summary())
        typer.echo(f"store: {res.store}")


@app.command("status")
def status_cmd(
    store: Annotated[Path, typer.Argument(help="store folder")],
    json_out: JsonOpt = False,
):
    """Designs done / total per level of a store."""
    from ..campaign.store import CampaignStore

    with user_errors():
        st = CampaignStore.open(store).status()
        if json_out:
            emit_json(st, cli_provenance())
            return
        typer.echo(
            f"{st['store']}: campaign {st['name'] or st['spec_hash'][:12]} "
            f"({st['sampler']}), {st['n_done']}/{st['n_designs']} designs, "
            f"{st['chunks_done']}/{st['chunks_total']} chunks"
            + (", complete" if st["complete"] else ", incomplete")
        )
        for lv, d in st["levels"].items():
            typer.echo(f"  {lv:6s} {d['done']}/{d['total']}")
        for d in st.get("chunks_damaged", []):
            lo, hi = d["designs"]
            typer.echo(
                f"  damaged: chunk {d['chunk']} (designs {lo}..{hi - 1}): {d['reason']}; "
                "run the campaign again to recompute it"
            )


@app.command("report")
def report_cmd(
    store: Annotated[Path, typer.Argument(help="store folder")],
    html: Annotated[Optional[Path], typer.Option("--html", help="write FILE.html")] = None,
    json_out: JsonOpt = False,
):
    """What the campaign tells: probability of hunting with its 95 % interval, maps and the
    boundary, sensitivity indices, confusion matrices; a self-contained HTML report."""
    from ..campaign.result import load_campaign
    from ..report.campaign import campaign_provenance, render_campaign

    with user_errors():
        if html is not None:
            check_output_path(html, (".html", ".htm"), "--html")
        res = load_campaign(store)
        base = campaign_provenance(res)
        ctx = cli_provenance()
        prov = {**base, "command": ctx.get("command"), "options": ctx.get("options")}
        outputs = Outputs()
        if html is not None:
            outputs.add(html, text_writer(render_campaign(res, provenance=prov)))
        outputs.commit()
        if json_out:
            emit_json(res.to_dict(series=False), prov)
            return
        typer.echo(res.summary())
        if html is not None:
            typer.echo(f"wrote {html}")


def sensitivity_cmd(
    params: ParamsOpt = "thesis",
    set_: SetOpt = None,
    system: SystemOpt = None,
    check: Annotated[
        bool, typer.Option("--check", help="also central finite differences of re-trimmed designs")
    ] = False,
    top: Annotated[int, typer.Option("--top", help="rows to print (text output)")] = 20,
    plot: Annotated[
        Optional[Path], typer.Option("--plot", help="ranking figure (.png, .svg or .pdf)")
    ] = None,
    json_out: JsonOpt = False,
):
    """Exact sensitivities of the critical mode to every parameter (implicit-function theorem
    on the model's AD derivatives), most influential first."""
    from ..stability.sensitivity import eigen_sensitivity

    with user_errors():
        integer(top, "--top", lo=1)
        check_figure_file(plot)
        ps = load_params(params, set_, system)
        res = eigen_sensitivity(ps, check=check)
        prov = cli_provenance(ps)
        outputs = Outputs()
        figure_file(outputs, plot, res.plot, prov)
        outputs.commit()
        if json_out:
            emit_json(res.to_dict(), prov)
            return
        df = res.to_frame()
        cols = [
            "key",
            "value",
            "unit",
            "d_max_real_d_log_p",
            "d_frequency_hz_d_log_p",
            "d_damping_d_log_p",
        ] + (["fd_d_max_real_d_log_p"] if check else [])
        lam = res.critical_eigenvalue
        typer.echo(
            f"{ps.name}: critical mode {lam.real:.5g} {'+' if lam.imag >= 0 else '-'} "
            f"{abs(lam.imag):.5g}j rad/s ({abs(lam.imag) / 6.283185307179586:.4g} Hz); "
            "change per unit relative change of each parameter:"
        )
        typer.echo(df[cols].head(top).to_string(index=False))


def sweep_cmd(
    vary: Annotated[
        List[str],
        typer.Option("--vary", help="KEY=START:STOP:N[:log], once (root locus) or twice (map)"),
    ],
    params: ParamsOpt = "thesis",
    set_: SetOpt = None,
    system: SystemOpt = None,
    out: Annotated[
        Optional[Path], typer.Option("--out", help="write the table (.csv or .parquet)")
    ] = None,
    plot: Annotated[
        Optional[Path],
        typer.Option("--plot", help="stability map / root locus (.png, .svg or .pdf)"),
    ] = None,
    workers: Annotated[
        Optional[int],
        typer.Option(
            "--workers",
            help="worker processes (default: this process below 2000 designs, else one per core)",
        ),
    ] = None,
    scheduler: SchedulerOpt = None,
    connect_timeout: ConnectTimeoutOpt = 5.0,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """Stability and DF verdicts over a grid of designs (a root locus for one key); blocks of
    designs on the campaign engine (for more keys, samplers, tolerances: lspump campaign)."""
    import math

    from ..campaign.engine import default_workers, engine_runner
    from ..stability.sweeps import sweep
    from .common import parse_grid

    with user_errors():
        _check_scheduler(scheduler, connect_timeout)
        parse_grid(vary, None, max_keys=2)  # the set's keys checked before anything is read
        if out is not None:
            check_output_path(out, (".csv", ".parquet"), "--out")
        check_figure_file(plot)
        if workers is not None:
            integer(workers, "--workers", lo=1, hi=1024)
        ps = load_params(params, set_, system)
        grid = parse_grid(vary, ps.params, max_keys=2)  # COMPONENT.KEY: the system's units
        n = math.prod(len(v) for v in grid.values())
        runner: Callable | None
        if scheduler is not None:
            runner = engine_runner("dask", None, scheduler, connect_timeout)
        else:
            w = workers or (1 if n < 2000 else default_workers())
            runner = engine_runner("dask", w) if w > 1 else None
        with progress_bar("sweep", enabled=not (json_out or quiet), amount=n, unit="designs") as cb:
            res = sweep(ps, grid, progress=cb, runner=runner)
        df = res.to_frame()
        prov = cli_provenance(ps)
        outputs = Outputs()
        if out is not None:
            outputs.add(out, table_writer(df, out, prov, result=res))
        figure_file(outputs, plot, res.plot, prov)
        outputs.commit()
        if json_out:
            emit_json(res.to_dict(), prov)
            return
        typer.echo(df.to_string(index=False, max_rows=60))
