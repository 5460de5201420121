"""``lspump reduce``, ``lspump routh``, ``lspump phase-plane`` and ``lspump rlocus``: the
thesis's future work, Ch. 8 items 2, 3 and 5 (model order reduction, Routh-Hurwitz, phase
plane, root loci; docs/future-work.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, List, Optional

import typer

from .._check import choice, integer, real
from ..errors import LspumpError
from ..io import Outputs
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
    parse_span,
    progress_bar,
    user_errors,
)

__all__ = [
    "reduce_cmd",
    "red_summary",
    "routh_cmd",
    "parse_range",
    "parse_vary",
    "rlocus_cmd",
    "phase_plane_cmd",
]

METHODS = ("balanced", "modal", "singular-perturbation")
PlotFileOpt = Annotated[
    Optional[Path], typer.Option("--plot", help="write the figure (.png, .svg or .pdf)")
]


def _write(plot, make_figure, prov):
    outputs = Outputs()
    figure_file(outputs, plot, make_figure, prov)
    outputs.commit()
    return outputs


def reduce_cmd(
    order: Annotated[int, typer.Option("--order", help="order of the reduced model")],
    params: ParamsOpt = "thesis",
    set_: SetOpt = None,
    system: SystemOpt = None,
    method: Annotated[
        str, typer.Option("--method", help="balanced | modal | singular-perturbation")
    ] = "balanced",
    case: Annotated[
        str, typer.Option("--case", help="loop of G(s) for the linear methods: spool | actuator")
    ] = "spool",
    scenarios: Annotated[
        Optional[str],
        typer.Option(
            "--scenarios",
            help="hunting sets compared by singular-perturbation (comma-separated; default "
            "thesis-scenario2,thesis-scenario3)",
        ),
    ] = None,
    plot: PlotFileOpt = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """Reduce the model: balanced or modal truncation of G(s) (H-infinity and DF errors), or
    singular perturbation of the nonlinear model simulated against the full model."""
    from ..stability.loop import CASES

    with user_errors():
        choice(method, "--method", METHODS)
        choice(case, "--case", sorted(CASES))
        if scenarios is not None and method != "singular-perturbation":
            raise LspumpError(
                f"--scenarios applies to --method singular-perturbation only (the linear "
                f"methods reduce G(s) of --params), got --method {method}"
            )
        if scenarios is None:
            scenarios = "thesis-scenario2,thesis-scenario3"
        check_figure_file(plot)
        ps = load_params(params, set_, system)
        n = ps.params.n_states
        if method == "singular-perturbation":
            doc, fig, summary = _reduce_nonlinear(ps, order, scenarios, plot, json_out, quiet)
        else:
            integer(order, "--order", lo=1, hi=n - 1)  # n itself is the full model
            from ..reduce.linear import reduce_linear

            with progress_bar(
                f"{method} truncation of {ps.name}", enabled=not (json_out or quiet)
            ) as cb:
                red = reduce_linear(ps, order, method, case=case)
                if cb:
                    cb(1.0)
            doc = red.to_dict()
            fig = red.plot() if plot is not None else None
            summary = red.summary()
        prov = cli_provenance(ps)
        outputs = _write(plot, lambda: fig, prov)
        if json_out:
            emit_json(doc, prov)
            return
        typer.echo(summary)
        for p in outputs.paths:
            typer.echo(f"wrote {p}")


def _reduce_nonlinear(ps, order, scenarios, plot, json_out, quiet):
    import numpy as np

    from ..reduce.nonlinear import default_slow_states, singular_perturbation
    from ..reduce.study import compare_reduction

    names = [s.strip() for s in scenarios.split(",") if s.strip()]
    if not names:
        raise LspumpError("--scenarios: give at least one parameter set")
    try:
        default_slow_states(ps.params, order)
    except LspumpError as e:
        raise LspumpError(f"--order: {e}") from None
    if order == ps.params.n_states:
        raise LspumpError(
            f"--order {order} is the full model: give a smaller order "
            f"({', '.join(str(ps.params.n_states - k) for k in (2, 4, 6))})"
        )
    red = singular_perturbation(ps, order)
    ev = red.eigenvalues
    full_ev = np.linalg.eigvals(red._op.jacobian())
    with progress_bar(
        f"order-{order} reduction against the full model", enabled=not (json_out or quiet)
    ) as cb:
        cmp = compare_reduction(
            (order,),
            step_set=ps,
            scenarios=names,
            progress=None if cb is None else (lambda f: cb(f)),
        )
    err = cmp.error(order)
    err["hinf_rel"] = red.hinf_error()
    doc = {
        "parameter_set": ps.name,
        "method": "singular-perturbation",
        "order": order,
        "full_order": ps.params.n_states,
        "slow": list(red.slow),
        "fast": list(red.fast),
        "eigenvalues": [[float(e.real), float(e.imag)] for e in ev],
        "eigenvalues_full": [[float(e.real), float(e.imag)] for e in full_ev],
        "hankel_singular_values": None,
        "error": err,
        "comparison": cmp.to_dict(series=False),
    }
    fig = None
    if plot is not None:
        figs = cmp.plot()
        fig = figs.get("step") if figs else None
    return doc, fig, red_summary(red, cmp)


def red_summary(red, cmp) -> str:
    """The terminal summary of ``lspump reduce --method singular-perturbation``.

    Parameters
    ----------
    red : ReducedModel
        The reduced model.
    cmp : NonlinearReduction
        Its comparison with the full model.
    """
    ev = ", ".join(f"{e.real:.4g}{e.imag:+.4g}j" for e in red.eigenvalues)
    return (
        f"singular perturbation of {red.parameter_set}: order {red.order} (slow "
        f"{', '.join(red.slow)}; quasi-steady {', '.join(red.fast)})\n  eigenvalues "
        f"{ev} rad/s\n" + cmp.summary()
    )


def routh_cmd(
    symbols: Annotated[
        str,
        typer.Option("--symbols", help="parameter keys kept as symbols, comma-separated (1 to 3)"),
    ],
    params: ParamsOpt = "thesis-scenario2",
    set_: SetOpt = None,
    system: SystemOpt = None,
    order: Annotated[
        int,
        typer.Option("--order", help="order of the singular-perturbation reduction (2, 4, 6 or 8)"),
    ] = 6,
    grid: Annotated[
        int,
        typer.Option(
            "--grid", help="values per symbol of the eigenvalue check (0.25x..4x nominal)"
        ),
    ] = 9,
    range_: Annotated[
        Optional[List[str]],
        typer.Option(
            "--range", help="KEY=START:STOP of the check grid for one symbol (units allowed)"
        ),
    ] = None,
    plot: PlotFileOpt = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """Routh-Hurwitz conditions of a reduced linear model in closed form (SymPy), checked
    against eigenvalues on a grid."""
    import numpy as np

    from ..reduce.nonlinear import default_slow_states
    from ..reduce.routh import routh_hurwitz

    with user_errors():
        check_figure_file(plot)
        from ..solve.keys import key_info

        keys = [s.strip() for s in symbols.split(",") if s.strip()]
        if not 1 <= len(keys) <= 3:
            raise LspumpError(
                f"--symbols: give 1 to 3 parameter keys separated by commas, got {symbols!r}"
            )
        if len(set(keys)) != len(keys):  # before any work
            raise LspumpError(f"--symbols: each key once, got {symbols!r}")
        integer(grid, "--grid", lo=2, hi=60)
        ps = load_params(params, set_, system)
        for k in keys:  # a Parameters field or COMPONENT.KEY of the system
            try:
                if key_info(ps.params, k).check != "number":
                    raise LspumpError(f"{k} is not a numeric parameter")
            except LspumpError as e:
                raise LspumpError(f"--symbols: {e}") from None
        try:
            default_slow_states(ps.params, order)
        except LspumpError as e:
            raise LspumpError(f"--order: {e}") from None
        values = {}
        for spec in range_ or []:
            k, a, b = parse_range(spec)
            if k not in keys:
                raise LspumpError(f"--range {k}: not one of --symbols {', '.join(keys)}")
            if k in values:
                raise LspumpError(f"--range: each key once, {k} is given twice")
            for v in (a, b):  # the grid lies between them: its ends decide
                try:
                    ps.params.replace(**{k: float(v)})
                except LspumpError as e:
                    raise LspumpError(f"--range {k}={v:g}: {e}") from None
            values[k] = np.geomspace(a, b, grid) if a > 0 and b > 0 else np.linspace(a, b, grid)
        with progress_bar(f"Routh-Hurwitz on {ps.name}", enabled=not (json_out or quiet)) as cb:
            if cb:
                cb(0.05, description="Routh-Hurwitz: symbolic Jacobian and determinant")
            rh = routh_hurwitz(ps, keys, order)
            if cb:
                cb(0.3, description="Routh-Hurwitz: eigenvalue check on the grid")
            rh.run_check(
                values or None,
                n=grid,
                progress=None if cb is None else (lambda f: cb(0.3 + 0.7 * f)),
            )
        prov = cli_provenance(ps)
        outputs = _write(plot, rh.plot, prov)
        if json_out:
            emit_json(rh.to_dict(), prov)
            return
        typer.echo(rh.summary())
        for p in outputs.paths:
            typer.echo(f"wrote {p}")


def parse_range(spec: str) -> tuple[str, float, float]:
    """``KEY=START:STOP`` of ``lspump routh --range`` (units allowed).

    Parameters
    ----------
    spec : str
        ``KEY=START:STOP``.
    """
    return parse_span(spec, "--range", ascending=True)


def parse_vary(spec: str) -> tuple[str, float, float, int]:
    """``KEY=START:STOP:N`` with optional units (``d=5mm:9mm:41``).

    Parameters
    ----------
    spec : str
        ``KEY=START:STOP:N``.
    """
    return parse_span(spec, "--vary", count=True, ascending=True)


def rlocus_cmd(
    vary: Annotated[
        List[str],
        typer.Option("--vary", help="KEY=START:STOP:N (units allowed); repeat for several keys"),
    ],
    params: ParamsOpt = "thesis",
    set_: SetOpt = None,
    system: SystemOpt = None,
    plot: PlotFileOpt = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """Root loci over design parameters (each swept alone), the critical mode tracked by
    eigenvector matching, its imaginary-axis crossings refined and reported."""
    from ..reduce.rlocus import root_locus

    with user_errors():
        check_figure_file(plot)
        specs = [parse_vary(v) for v in vary]
        keys = [s[0] for s in specs]
        if len(set(keys)) != len(keys):
            raise LspumpError(f"--vary: each key once, got {', '.join(keys)}")
        ps = load_params(params, set_, system)
        specs = [
            parse_span(v, "--vary", count=True, ascending=True, params=ps.params)
            if "." in s[0]
            else s
            for v, s in zip(vary, specs)
        ]  # component keys: their units from the system
        with progress_bar(f"root loci of {ps.name}", enabled=not (json_out or quiet)) as cb:
            rl = root_locus(
                ps,
                [(k, a, b, n) for k, a, b, n in specs],
                progress=None if cb is None else (lambda f: cb(f)),
            )
        prov = cli_provenance(ps)
        outputs = _write(plot, rl.plot, prov)
        if json_out:
            emit_json(rl.to_dict(), prov)
            return
        typer.echo(rl.summary())
        for p in outputs.paths:
            typer.echo(f"wrote {p}")


def phase_plane_cmd(
    params: ParamsOpt = "thesis-scenario2",
    set_: SetOpt = None,
    system: SystemOpt = None,
    t_full: Annotated[
        float, typer.Option("--t-full", help="length of the full model's trajectory [s]")
    ] = 1.0,
    grid: Annotated[int, typer.Option("--grid", help="vector-field points per axis")] = 21,
    plot: PlotFileOpt = None,
    json_out: JsonOpt = False,
    quiet: QuietOpt = False,
):
    """Phase plane (x1, x6) of the order-2 singular-perturbation reduction: vector field,
    nullclines, equilibria, limit cycle, and the full model's trajectory projected."""
    from ..reduce.phase_plane import phase_plane

    with user_errors():
        check_figure_file(plot)
        integer(grid, "--grid", lo=5, hi=81)
        real(t_full, "--t-full", lo=0.0, hi=20.0, lo_open=True, unit="s")
        ps = load_params(params, set_, system)
        with progress_bar(f"phase plane of {ps.name}", enabled=not (json_out or quiet)) as cb:
            pp = phase_plane(
                ps, n_grid=grid, t_full=t_full, progress=None if cb is None else (lambda f: cb(f))
            )
        prov = cli_provenance(ps)
        outputs = _write(plot, pp.plot, prov)
        if json_out:
            emit_json(pp.to_dict(), prov)
            return
        typer.echo(pp.summary())
        for p in outputs.paths:
            typer.echo(f"wrote {p}")
