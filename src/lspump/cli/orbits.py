"""``lspump orbit`` and ``lspump continuation``: exact periodic orbits and bifurcations."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from .. import _check
from ..errors import LspumpError
from ..io import Outputs, check_output_dir, check_output_path
from .common import (
    AtolOpt,
    JsonOpt,
    ParamsOpt,
    PlotFormatOpt,
    QuietOpt,
    RtolOpt,
    SetOpt,
    SystemOpt,
    check_figure_file,
    cli_provenance,
    emit_json,
    figure_file,
    figure_outputs,
    load_params,
    make_solver,
    parse_span,
    progress_bar,
    table_writer,
    user_errors,
)

__all__ = ["orbit_cmd", "continuation_cmd", "scoreboard_cmd"]

SegmentsOpt = Annotated[
    Optional[int], typer.Option("--segments", help="shooting segments (1 = single)")
]


# ShootingOptions (lspump.orbits.options), one flag per field
TolOpt = Annotated[
    Optional[float],
    typer.Option("--tol", help="Newton tolerance on max |R_i| [scaled states] (default 1e-5)"),
]
MaxIterOpt = Annotated[
    Optional[int], typer.Option("--max-iter", help="Newton iterations at most (default 25)")
]
MaxSegmentsOpt = Annotated[
    Optional[int],
    typer.Option(
        "--max-segments", help="retry a stagnated orbit with 2M, 4M ... segments up to this (16)"
    ),
]
RetryFactorOpt = Annotated[
    Optional[float],
    typer.Option(
        "--retry-factor", help="... when its residual is below this times --tol (default 1000)"
    ),
]
MinPeriodOpt = Annotated[
    Optional[float],
    typer.Option(
        "--min-period-ratio", help="the period stays above this times the guess during Newton (0.2)"
    ),
]
MaxPeriodOpt = Annotated[
    Optional[float],
    typer.Option(
        "--max-period-ratio", help="the period stays below this times the guess during Newton (5)"
    ),
]
NDenseOpt = Annotated[
    Optional[int],
    typer.Option("--n-dense", help="grid intervals of the reported period (default 1024)"),
]
# SettleOptions: the simulation that settles onto the cycle
SettleTMaxOpt = Annotated[
    Optional[float],
    typer.Option("--settle-t-max", help="longest settling simulation [s] (default 30)"),
]
SettleTolOpt = Annotated[
    Optional[float],
    typer.Option(
        "--settle-tol", help="peak-to-peak change between windows that counts as settled (0.01)"
    ),
]
SettleMinWindowOpt = Annotated[
    Optional[float],
    typer.Option("--settle-min-window", help="shortest settling window [s] (default 0.25)"),
]
SettleWindowOpt = Annotated[
    Optional[float],
    typer.Option(
        "--settle-window-periods", help="settling window in periods of the least stable mode (30)"
    ),
]
SettlePerturbationOpt = Annotated[
    Optional[float],
    typer.Option(
        "--settle-perturbation",
        help="start off the equilibrium by this share of the state scale (0.05)",
    ),
]


def _flag(name: str, prefix: str = "") -> str:
    """The flag of an option field: ``h_max`` -> ``--h-max``; ``t_max`` of the settle options
    -> ``--settle-t-max`` (``settle_tol`` stays ``--settle-tol``)."""
    full = name if name.startswith(prefix) else prefix + name
    return "--" + full.replace("_", "-")


def _options(cls, values: dict, prefix: str = "", **nested):
    """``cls(**values)`` from the flags given (``None``: the default); a bad value is the
    error of its flag (``e.argument`` is the field)."""
    given = {k: v for k, v in values.items() if v is not None}
    try:
        return cls(**given, **nested)
    except LspumpError as e:
        if e.argument is None:
            raise
        flag = _flag(e.argument, prefix)
        raise LspumpError(f"{flag}: {e}", argument=flag, value=e.value, valid=e.valid) from None


def orbit_cmd(
    params: ParamsOpt = "thesis-scenario2",
    set_: SetOpt = None,
    system: SystemOpt = None,
    segments: SegmentsOpt = None,
    tol: TolOpt = None,
    max_iter: MaxIterOpt = None,
    max_segments: MaxSegmentsOpt = None,
    retry_factor: RetryFactorOpt = None,
    min_period_ratio: MinPeriodOpt = None,
    max_period_ratio: MaxPeriodOpt = None,
    n_dense: NDenseOpt = None,
    settle_t_max: SettleTMaxOpt = None,
    settle_tol: SettleTolOpt = None,
    settle_min_window: SettleMinWindowOpt = None,
    settle_window_periods: SettleWindowOpt = None,
    settle_perturbation: SettlePerturbationOpt = None,
    rtol: RtolOpt = None,
    atol: AtolOpt = None,
    out: Annotated[
        Optional[Path],
        typer.Option("--out", help="write one period as a time series (.csv or .parquet)"),
    ] = None,
    plot: Annotated[
        Optional[Path],
        typer.Option(
            "--plot",
            help="write the orbit's figures into this folder (--plot-format: png, svg, pdf)",
        ),
    ] = None,
    plot_format: PlotFormatOpt = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """The exact periodic orbit (multiple shooting) with its Floquet multipliers.

    Every setting of :class:`~lspump.orbits.options.ShootingOptions` is a flag (``--tol``,
    ``--max-iter`` ...), those of its ``settle`` :class:`~lspump.orbits.options.SettleOptions`
    are ``--settle-...``."""
    from ..orbits.options import SettleOptions, ShootingOptions
    from ..orbits.shooting import ORBIT_SOLVER, find_orbit
    from ..plotting.common import parse_plot_formats

    with user_errors():
        formats = parse_plot_formats(plot_format)
        if out is not None:
            check_output_path(out, (".csv", ".parquet"), "--out")
        if plot is not None:
            check_output_dir(plot, "--plot")
        settle = _options(
            SettleOptions,
            {
                "t_max": settle_t_max,
                "settle_tol": settle_tol,
                "min_window": settle_min_window,
                "window_periods": settle_window_periods,
                "perturbation": settle_perturbation,
            },
            prefix="settle_",
        )
        options = _options(
            ShootingOptions,
            {
                "segments": segments,
                "tol": tol,
                "max_iter": max_iter,
                "max_segments": max_segments,
                "retry_factor": retry_factor,
                "min_period_ratio": min_period_ratio,
                "max_period_ratio": max_period_ratio,
                "n_dense": n_dense,
            },
            settle=settle,
        )
        ps = load_params(params, set_, system)
        solver = make_solver("auto", rtol, atol, default=ORBIT_SOLVER)
        with progress_bar(f"orbit of {ps.name}", enabled=not (json_out or quiet), total=None) as cb:
            if cb:
                cb(description=f"orbit of {ps.name}: simulating to a settled cycle, shooting")
            orb = find_orbit(ps, solver=solver, options=options)
        prov = cli_provenance(ps, solver)
        outputs = Outputs()
        if out is not None:
            df = orb.to_frame()
            outputs.add(out, table_writer(df, out, prov, result=orb))
        if plot is not None:
            figure_outputs(outputs, orb.plot(), plot, formats, prov, prefix="orbit_")
        outputs.commit()
        if json_out:
            emit_json(orb.to_dict(), prov)
            return
        typer.echo(orb.summary())
        for p in outputs.paths:
            typer.echo(f"wrote {p}")


def continuation_cmd(
    vary: Annotated[str, typer.Option("--vary", help="KEY=START:STOP (units allowed)")],
    params: ParamsOpt = "thesis-scenario2",
    set_: SetOpt = None,
    system: SystemOpt = None,
    no_cycles: Annotated[
        bool, typer.Option("--no-cycles", help="equilibria and their bifurcations only")
    ] = False,
    segments: SegmentsOpt = None,
    max_points: Annotated[
        Optional[int], typer.Option("--max-points", help="equilibria at most (default 400)")
    ] = None,
    max_cycle_points: Annotated[
        Optional[int],
        typer.Option("--max-cycle-points", help="points per cycle branch at most (default 60)"),
    ] = None,
    h0: Annotated[
        Optional[float],
        typer.Option("--h0", help="equilibria: first step [scaled arclength] (default 0.01)"),
    ] = None,
    h_min: Annotated[
        Optional[float], typer.Option("--h-min", help="equilibria: smallest step (default 1e-8)")
    ] = None,
    h_max: Annotated[
        Optional[float], typer.Option("--h-max", help="equilibria: largest step (default 0.1)")
    ] = None,
    newton_tol: Annotated[
        Optional[float],
        typer.Option("--newton-tol", help="equilibria: corrector tolerance (default 1e-11)"),
    ] = None,
    newton_max_iter: Annotated[
        Optional[int],
        typer.Option("--newton-max-iter", help="equilibria: corrector iterations (default 8)"),
    ] = None,
    cycle_h0: Annotated[
        Optional[float], typer.Option("--cycle-h0", help="cycles: first step (default 0.05)")
    ] = None,
    cycle_h_min: Annotated[
        Optional[float], typer.Option("--cycle-h-min", help="cycles: smallest step (default 1e-6)")
    ] = None,
    cycle_h_max: Annotated[
        Optional[float], typer.Option("--cycle-h-max", help="cycles: largest step (default 50)")
    ] = None,
    cycle_max_range_step: Annotated[
        Optional[float],
        typer.Option(
            "--cycle-max-range-step", help="cycles: largest step as a share of the range (0.05)"
        ),
    ] = None,
    cycle_tol: Annotated[
        Optional[float],
        typer.Option(
            "--cycle-tol", help="cycles: corrector tolerance [scaled states] (default 1e-5)"
        ),
    ] = None,
    cycle_max_iter: Annotated[
        Optional[int],
        typer.Option("--cycle-max-iter", help="cycles: corrector iterations (default 12)"),
    ] = None,
    hopf_xtol: Annotated[
        Optional[float],
        typer.Option("--hopf-xtol", help="Hopf points: relative tolerance (default 1e-10)"),
    ] = None,
    hopf_eps: Annotated[
        Optional[float],
        typer.Option(
            "--hopf-eps", help="amplitude of the first cycle off a Hopf point (default 0.02)"
        ),
    ] = None,
    grazing_tol: Annotated[
        Optional[float],
        typer.Option(
            "--grazing-tol", help="grazing: closest approach as a share of the swing (default 2e-3)"
        ),
    ] = None,
    rtol: RtolOpt = None,
    atol: AtolOpt = None,
    plot: Annotated[
        Optional[Path], typer.Option("--plot", help="bifurcation diagram (.png, .svg or .pdf)")
    ] = None,
    out: Annotated[
        Optional[Path], typer.Option("--out", help="write the points (.parquet or .csv)")
    ] = None,
    overlay: Annotated[
        int,
        typer.Option(
            "--overlay",
            help="DF predictions and long simulations at N values across the range "
            "(on the diagram and in the JSON)",
        ),
    ] = 0,
    t_sim: Annotated[
        float, typer.Option("--t-sim", help="length of each overlay simulation [s]")
    ] = 8.0,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """Continuation of equilibria and cycles in one parameter, bifurcations, bistable ranges.

    Every setting of :class:`~lspump.orbits.options.ContinuationOptions` is a flag
    (``--h-max``, ``--cycle-tol`` ...)."""
    from ..orbits.continuation import continuation
    from ..orbits.options import ContinuationOptions
    from ..orbits.shooting import ORBIT_SOLVER
    from ..study.bifurcation import bifurcation_study

    with user_errors():
        key, a, b = parse_span(vary)
        check_figure_file(plot)
        if out is not None:
            check_output_path(out, (".csv", ".parquet"), "--out")
        options = _options(
            ContinuationOptions,
            {
                "segments": segments,
                "max_points": max_points,
                "max_cycle_points": max_cycle_points,
                "h0": h0,
                "h_min": h_min,
                "h_max": h_max,
                "newton_tol": newton_tol,
                "newton_max_iter": newton_max_iter,
                "cycle_h0": cycle_h0,
                "cycle_h_min": cycle_h_min,
                "cycle_h_max": cycle_h_max,
                "cycle_max_range_step": cycle_max_range_step,
                "cycle_tol": cycle_tol,
                "cycle_max_iter": cycle_max_iter,
                "hopf_xtol": hopf_xtol,
                "hopf_eps": hopf_eps,
                "grazing_tol": grazing_tol,
            },
        )
        _check.integer(overlay, "--overlay", lo=0, hi=200)
        _check.real(t_sim, "--t-sim", lo=0.1, hi=100, unit="s")
        ps = load_params(params, set_, system)
        if "." in key:  # a component key: its unit from the system
            key, a, b = parse_span(vary, params=ps.params)
        solver = make_solver("auto", rtol, atol, default=ORBIT_SOLVER)
        with progress_bar(f"continuation in {key}", enabled=not (json_out or quiet)) as cb:
            prog = (lambda f, what: cb(f, description=f"continuation: {what}")) if cb else None
            opts = dict(cycles=not no_cycles, options=options, solver=solver, progress=prog)
            res = (
                bifurcation_study(ps, key, a, b, n_overlay=overlay, t_sim=t_sim, **opts)
                if overlay
                else continuation(ps, key, a, b, **opts)
            )
        prov = cli_provenance(ps, solver)
        outputs = Outputs()
        figure_file(outputs, plot, res.plot, prov)
        if out is not None:
            df = res.to_frame()
            outputs.add(out, table_writer(df, out, prov, result=res))
        outputs.commit()
        if json_out:
            emit_json(res.to_dict(), prov)
            return
        typer.echo(res.summary())
        for p in outputs.paths:
            typer.echo(f"wrote {p}")


def scoreboard_cmd(
    random: Annotated[
        int,
        typer.Option(
            "--random", help="random designs around `thesis` besides the named sets and ranges"
        ),
    ] = 80,
    seed: Annotated[int, typer.Option("--seed", help="seed of the random designs")] = 1,
    workers: Annotated[
        Optional[int], typer.Option("--workers", help="local processes (default: one per core)")
    ] = None,
    out: Annotated[
        Optional[Path], typer.Option("--out", help="one row per design (.csv or .parquet)")
    ] = None,
    plot: Annotated[
        Optional[Path],
        typer.Option("--plot", help="DF frequency against the exact orbit's (.png, .svg or .pdf)"),
    ] = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """The describing function scored against exact periodic orbits over many designs."""
    from ..study.scoreboard import default_designs, scoreboard

    with user_errors():
        if out is not None:
            check_output_path(out, (".csv", ".parquet"), "--out")
        check_figure_file(plot)
        _check.integer(random, "--random", lo=0, hi=100_000)
        _check.integer(seed, "--seed", lo=0)  # NumPy's seeds are >= 0
        if workers is not None:
            _check.integer(workers, "--workers", lo=1, hi=256)
        designs = default_designs(n_random=random, seed=seed)
        with progress_bar(
            f"scoreboard of {len(designs)} designs",
            enabled=not (json_out or quiet),
            amount=len(designs),
            unit="designs",
        ) as cb:
            sb = scoreboard(designs, workers=workers, progress=(lambda f: cb(f)) if cb else None)
        prov = cli_provenance()
        outputs = Outputs()
        if out is not None:
            df = sb.to_frame()
            outputs.add(out, table_writer(df, out, prov, result=sb))
        figure_file(outputs, plot, sb.plot, prov)
        outputs.commit()
        if json_out:
            emit_json(sb.to_dict(), prov)
            return
        typer.echo(sb.summary())
        for p in outputs.paths:
            typer.echo(f"wrote {p}")
