"""Bad arguments to the Python API added since the first bad-input suite: the option objects
(shooting, continuation, harmonic balance, settling), find_orbit, continuation,
harmonic_balance, bifurcation_study, scoreboard, eigen_sensitivity, the reductions (linear,
singular perturbation, phase plane, root locus, Routh-Hurwitz, the reduction comparison),
work cycles and energy accounting, the FMU export, campaigns (run_campaign, the spec text,
the Wilson interval), the design page (evaluate, serve) and result loading. Each case one bad
argument: lspump's own error (LspumpTypeError for a wrong type, also a TypeError) whose
message names the argument and the problem, never an exception from deep inside.

And NumPy scalars, which must be ACCEPTED wherever a number is (returned as plain Python
values)."""

import math
import os

import numpy as np
import pytest

import lspump
from lspump import campaign as C
from lspump import efficiency as E
from lspump import export as X
from lspump import reduce as R
from lspump.app import design as D
from lspump.app import server as SV
from lspump.campaign.engine import backend
from lspump.errors import LspumpError, LspumpTypeError
from lspump.orbits import (
    ContinuationOptions,
    HarmonicBalanceOptions,
    SettleOptions,
    ShootingOptions,
)
from lspump.results import load_result
from lspump.study.scoreboard import default_designs

p = lspump.load("thesis")
p2 = lspump.load("thesis-scenario2")
op = lspump.trim(p)
G = lspump.loop_transfer(op, "spool")
SPEC = C.parse_spec(
    '[campaign]\nparams = "thesis"\nsampler = "lhs"\nn = 4\nlevels = ["eig"]\n'
    "[vary]\nK_AG = { low = 1, high = 30 }\n"
)


def _load_missing():
    return load_result("nosuch.json")


# (id, call, exception type, regex the message must match)
CASES = [
    ("shoot-tol-neg", lambda: ShootingOptions(tol=-1), LspumpError, r"tol must be .*, got -1"),
    (
        "shoot-tol-nan",
        lambda: ShootingOptions(tol=float("nan")),
        LspumpError,
        r"tol must be .*, got nan",
    ),
    (
        "shoot-maxiter-0",
        lambda: ShootingOptions(max_iter=0),
        LspumpError,
        r"max_iter must be .*, got 0",
    ),
    (
        "shoot-seg-float",
        lambda: ShootingOptions(segments=1.5),
        LspumpTypeError,
        r"segments must be .*, got 1\.5",
    ),
    (
        "shoot-seg-bool",
        lambda: ShootingOptions(segments=True),
        LspumpTypeError,
        r"segments must be .*, got True",
    ),
    (
        "shoot-seg-str",
        lambda: ShootingOptions(segments="2"),
        LspumpTypeError,
        r"segments must be .*, got '2'",
    ),
    (
        "shoot-ndense-1",
        lambda: ShootingOptions(n_dense=1),
        LspumpError,
        r"n_dense must be .*, got 1",
    ),
    (
        "shoot-ratio-swap",
        lambda: ShootingOptions(min_period_ratio=3.0, max_period_ratio=2.0),
        LspumpError,
        r"min_period_ratio must be .*, got 3\.0",
    ),
    (
        "shoot-settle-type",
        lambda: ShootingOptions(settle={"t_max": 3}),
        LspumpTypeError,
        r"settle must be .*, got dict",
    ),
    ("cont-h0-0", lambda: ContinuationOptions(h0=0), LspumpError, r"h0 must be .*, got 0"),
    (
        "cont-hmin-gt-hmax",
        lambda: ContinuationOptions(h_min=1.0, h_max=0.1),
        LspumpError,
        r"h0 must lie between h_min and h_max, got h_min = 1, h0 = 0\.01, h_max = 0\.1",
    ),
    (
        "cont-newton-tol-neg",
        lambda: ContinuationOptions(newton_tol=-1),
        LspumpError,
        r"newton_tol must be .*, got -1",
    ),
    (
        "cont-maxpoints-0",
        lambda: lspump.continuation(p, "K_AG", 1.0, 2.0, max_points=0),
        LspumpError,
        r"max_points must be .*, got 0",
    ),
    (
        "cont-seg-1",
        lambda: ContinuationOptions(segments=1),
        LspumpError,
        r"segments must be .*, got 1",
    ),
    (
        "cont-cycle-h-swap",
        lambda: ContinuationOptions(cycle_h_min=10.0, cycle_h_max=1.0),
        LspumpError,
        r"cycle_h0 must lie between cycle_h_min and cycle_h_max, got cycle_h_min = 10,",
    ),
    (
        "hb-harm-0",
        lambda: HarmonicBalanceOptions(harmonics=0),
        LspumpError,
        r"harmonics must be .*, got 0",
    ),
    ("hb-tol-0", lambda: HarmonicBalanceOptions(tol=0), LspumpError, r"tol must be .*, got 0"),
    (
        "hb-growth-half",
        lambda: HarmonicBalanceOptions(growth=0.5),
        LspumpError,
        r"growth must be .*, got 0\.5",
    ),
    (
        "hb-ntime-small",
        lambda: lspump.harmonic_balance(p2, H=5, n_time=3),
        LspumpError,
        r"harmonic balance: n_time = 3 is too few AFT samples for H = 5 \(need at least",
    ),
    (
        "hb-events-str",
        lambda: HarmonicBalanceOptions(events="yes"),
        LspumpTypeError,
        r"events must be .*, got 'yes'",
    ),
    ("settle-tmax-0", lambda: SettleOptions(t_max=0), LspumpError, r"t_max must be .*, got 0"),
    (
        "settle-tol-neg",
        lambda: SettleOptions(settle_tol=-1),
        LspumpError,
        r"settle_tol must be .*, got -1",
    ),
    (
        "settle-pert-inf",
        lambda: SettleOptions(perturbation=float("inf")),
        LspumpError,
        r"perturbation must be .*, got inf",
    ),
    (
        "find-orbit-seg0",
        lambda: lspump.find_orbit(p2, segments=0),
        LspumpError,
        r"segments must be .*, got 0",
    ),
    (
        "find-orbit-tol-neg",
        lambda: lspump.find_orbit(p2, tol=-1),
        LspumpError,
        r"tol must be .*, got -1",
    ),
    (
        "find-orbit-maxiter0",
        lambda: lspump.find_orbit(p2, max_iter=0),
        LspumpError,
        r"max_iter must be .*, got 0",
    ),
    (
        "find-orbit-params-str",
        lambda: lspump.find_orbit("thesis"),
        LspumpTypeError,
        r"find_orbit: params must be .*, got str",
    ),
    (
        "find-orbit-guess-bad",
        lambda: lspump.find_orbit(p2, guess=[1, 2, 3]),
        LspumpTypeError,
        r"shoot: guess must be .*, got list",
    ),
    (
        "find-orbit-options-type",
        lambda: lspump.find_orbit(p2, options={"segments": 2}),
        LspumpTypeError,
        r"options must be .*, got dict",
    ),
    (
        "find-orbit-solver-type",
        lambda: lspump.find_orbit(p2, solver="cvodes"),
        LspumpTypeError,
        r"solver must be .*, got str",
    ),
    (
        "cont-equal",
        lambda: lspump.continuation(p, "K_AG", 1.0, 1.0),
        LspumpError,
        r"continuation: START and STOP must be two different finite numbers, got 1\.0, 1\.0",
    ),
    (
        "cont-key-bogus",
        lambda: lspump.continuation(p, "bogus", 1.0, 2.0),
        LspumpError,
        r"unknown parameter 'bogus'; see 'lspump params show'",
    ),
    (
        "cont-key-choice",
        lambda: lspump.continuation(p, "load_model", 1.0, 2.0),
        LspumpError,
        r"load_model is not a numeric parameter",
    ),
    (
        "cont-start-nan",
        lambda: lspump.continuation(p, "K_AG", float("nan"), 2.0),
        LspumpError,
        r"start must be .*, got nan",
    ),
    (
        "cont-start-str",
        lambda: lspump.continuation(p, "K_AG", "1", 2.0),
        LspumpTypeError,
        r"start must be .*, got '1'",
    ),
    (
        "cont-cycles-str",
        lambda: lspump.continuation(p, "K_AG", 1.0, 2.0, cycles="yes"),
        LspumpTypeError,
        r"cycles must be .*, got 'yes'",
    ),
    (
        "cont-outside-phys",
        lambda: lspump.continuation(p, "K_AG", -5.0, 2.0),
        LspumpError,
        r"parameter K_AG \(actuator viscous damping gain\) must be .*, got -5\.0",
    ),
    (
        "cont-maxpoints-0",
        lambda: lspump.continuation(p, "K_AG", 1.0, 2.0, max_points=0),
        LspumpError,
        r"max_points must be .*, got 0",
    ),
    (
        "cont-progress-str",
        lambda: lspump.continuation(p, "K_AG", 1.0, 2.0, progress="x"),
        LspumpTypeError,
        r"continuation: progress must be .*, got str",
    ),
    (
        "hb-tol-neg",
        lambda: lspump.harmonic_balance(p2, H=5, tol=-1),
        LspumpError,
        r"tol must be .*, got -1",
    ),
    (
        "hb-ntime-small",
        lambda: lspump.harmonic_balance(p2, H=5, n_time=3),
        LspumpError,
        r"harmonic balance: n_time = 3 is too few AFT samples for H = 5 \(need at least",
    ),
    (
        "hb-phase-bogus",
        lambda: lspump.harmonic_balance(p2, H=5, phase_state="x99"),
        LspumpError,
        r"harmonic balance: phase_state 'x99' is not a state \(states x1, x2, x3, x4, x5,",
    ),
    (
        "hb-phase-int-out",
        lambda: lspump.harmonic_balance(p2, H=5, phase_state=42),
        LspumpError,
        r"harmonic balance: phase_state must be .*, got 42",
    ),
    (
        "hb-guess-bad",
        lambda: lspump.harmonic_balance(p2, H=5, guess="x"),
        LspumpTypeError,
        r"harmonic_balance: guess must be .*, got str",
    ),
    (
        "hb-system-str",
        lambda: lspump.harmonic_balance("thesis", H=5),
        LspumpTypeError,
        r"harmonic_balance: system_or_params must be .*, got str",
    ),
    (
        "bif-overlay-neg",
        lambda: lspump.bifurcation_study(p, "K_AG", 1.0, 2.0, n_overlay=-1),
        LspumpError,
        r"n_overlay must be .*, got -1",
    ),
    (
        "bif-tsim-0",
        lambda: lspump.bifurcation_study(p, "K_AG", 1.0, 2.0, t_sim=0),
        LspumpError,
        r"t_sim must be .*, got 0",
    ),
    (
        "bif-key-bogus",
        lambda: lspump.bifurcation_study(p, "bogus", 1.0, 2.0),
        LspumpError,
        r"unknown parameter 'bogus'; see 'lspump params show'",
    ),
    (
        "score-designs-str",
        lambda: lspump.scoreboard("abc"),
        LspumpTypeError,
        r"scoreboard: designs must be .*, got str",
    ),
    ("score-designs-empty", lambda: lspump.scoreboard([]), LspumpError, r"scoreboard: no designs"),
    (
        "score-workers-0",
        lambda: lspump.scoreboard([("x", {"base": "thesis"})], workers=0),
        LspumpError,
        r"workers must be .*, got 0",
    ),
    (
        "score-default-seed-neg",
        lambda: default_designs(2, -1),
        LspumpError,
        r"seed must be .*, got -1",
    ),
    (
        "score-default-n-neg",
        lambda: default_designs(-2, 1),
        LspumpError,
        r"n_random must be .*, got -2",
    ),
    (
        "score-default-seed-float",
        lambda: default_designs(2, 1.5),
        LspumpTypeError,
        r"seed must be .*, got 1\.5",
    ),
    (
        "sens-keys-bogus",
        lambda: lspump.eigen_sensitivity(p, keys=["bogus"]),
        LspumpError,
        r"unknown parameter 'bogus'; see 'lspump params show'",
    ),
    (
        "sens-keys-str",
        lambda: lspump.eigen_sensitivity(p, keys="K_AG"),
        LspumpError,
        r"eigen_sensitivity: keys must be a non-empty list of parameter names",
    ),
    (
        "sens-relstep-0",
        lambda: lspump.eigen_sensitivity(p, rel_step=0),
        LspumpError,
        r"rel_step must be .*, got 0",
    ),
    (
        "sens-relstep-big",
        lambda: lspump.eigen_sensitivity(p, rel_step=2.0),
        LspumpError,
        r"rel_step must be .*, got 2\.0",
    ),
    (
        "sens-check-str",
        lambda: lspump.eigen_sensitivity(p, check="yes"),
        LspumpTypeError,
        r"check must be .*, got 'yes'",
    ),
    (
        "sens-op-str",
        lambda: lspump.eigen_sensitivity(p, op="x"),
        LspumpTypeError,
        r"eigen_sensitivity: op must be .*, got str",
    ),
    ("redlin-order-0", lambda: R.reduce_linear(p, 0), LspumpError, r"order must be .*, got 0"),
    (
        "redlin-order-float",
        lambda: R.reduce_linear(p, 1.5),
        LspumpTypeError,
        r"order must be .*, got 1\.5",
    ),
    (
        "redlin-order-big",
        lambda: R.reduce_linear(p, 100),
        LspumpError,
        r"order must be .*, got 100",
    ),
    (
        "redlin-method",
        lambda: R.reduce_linear(p, 2, "svd"),
        LspumpError,
        r"method must be .*, got 'svd'",
    ),
    (
        "redlin-case",
        lambda: R.reduce_linear(p, 2, case="valve"),
        LspumpError,
        r"case must be .*, got 'valve'",
    ),
    ("redloop-order-neg", lambda: R.reduce_loop(G, -1), LspumpError, r"order must be .*, got -1"),
    ("sp-order-3", lambda: R.singular_perturbation(p, 3), LspumpError, r"order must be .*, got 3"),
    (
        "sp-slow-bogus",
        lambda: R.singular_perturbation(p, slow=["bogus"]),
        LspumpError,
        r"slow states \['bogus'\] are not states of the motor model \(x1, x2, x3, x4, x5,",
    ),
    (
        "sp-u-shape",
        lambda: R.singular_perturbation(p, 2, u=[1, 2]),
        LspumpError,
        r"inputs u must be 3 finite numbers \(A_o \[m\^2\], omega_p \[rad/s\], p_load \[Pa\]\),",
    ),
    ("dss-order-3", lambda: R.default_slow_states(p, 3), LspumpError, r"order must be .*, got 3"),
    ("pp-grid-2", lambda: R.phase_plane(p2, n_grid=2), LspumpError, r"n_grid must be .*, got 2"),
    ("pp-tfull-0", lambda: R.phase_plane(p2, t_full=0), LspumpError, r"t_full must be .*, got 0"),
    (
        "pp-dtsave-0",
        lambda: R.phase_plane(p2, dt_save=0),
        LspumpError,
        r"dt_save must be .*, got 0",
    ),
    (
        "pp-rtol-0",
        lambda: R.phase_plane(p2, cycle_rtol=0),
        LspumpError,
        r"cycle_rtol must be .*, got 0",
    ),
    ("pp-null-1", lambda: R.phase_plane(p2, n_null=1), LspumpError, r"n_null must be .*, got 1"),
    (
        "pp-treduced-neg",
        lambda: R.phase_plane(p2, t_reduced=-1),
        LspumpError,
        r"t_reduced must be .*, got -1",
    ),
    ("rl-n-1", lambda: R.root_locus(p, {"K_AG": (1, 5)}, n=1), LspumpError, r"n must be .*, got 1"),
    (
        "rl-minmatch-2",
        lambda: R.root_locus(p, {"K_AG": (1, 5)}, min_match=2),
        LspumpError,
        r"min_match must be .*, got 2",
    ),
    (
        "rl-vary-str",
        lambda: R.root_locus(p, "K_AG"),
        LspumpTypeError,
        r"root_locus: vary must be \{key: \(start, stop\[, n\]\)\} \(a range\), \{key: \[v1, v2,",
    ),
    (
        "rl-vary-empty",
        lambda: R.root_locus(p, {}),
        LspumpError,
        r"root_locus: vary at least one parameter",
    ),
    (
        "rl-key-bogus",
        lambda: R.root_locus(p, {"bogus": (1, 2)}),
        LspumpError,
        r"unknown parameter 'bogus'; see 'lspump params show'",
    ),
    (
        "rl-nan",
        lambda: R.root_locus(p, {"K_AG": (float("nan"), 2)}),
        LspumpError,
        r"root locus: K_AG: a range is \(start, stop\[, n\]\) with numbers in SI, got \(nan, 2\)",
    ),
    (
        "rl-list-empty",
        lambda: R.root_locus(p, {"K_AG": []}),
        LspumpError,
        r"root locus: K_AG needs 2\.\.2000 distinct values, got 0",
    ),
    (
        "rh-empty",
        lambda: R.routh_hurwitz(p, []),
        LspumpTypeError,
        r"routh_hurwitz: symbols: give 1 to 3 parameter keys, e\.g\.",
    ),
    (
        "rh-dup",
        lambda: R.routh_hurwitz(p, ["K_AG", "K_AG"]),
        LspumpError,
        r"routh_hurwitz: symbols: give 1 to 3 distinct parameter keys, got K_AG, K_AG",
    ),
    (
        "rh-4",
        lambda: R.routh_hurwitz(p, ["K_AG", "d", "beta", "V_c"]),
        LspumpError,
        r"routh_hurwitz: symbols: give 1 to 3 distinct parameter keys, got K_AG, d, beta,",
    ),
    (
        "rh-order-3",
        lambda: R.routh_hurwitz(p, ["K_AG"], order=3),
        LspumpError,
        r"order must be .*, got 3",
    ),
    (
        "rh-bogus",
        lambda: R.routh_hurwitz(p, ["bogus"]),
        LspumpError,
        r"unknown parameter 'bogus'; see 'lspump params show'",
    ),
    (
        "cmp-orders-3",
        lambda: R.compare_reduction(orders=(3,)),
        LspumpError,
        r"order must be .*, got 3",
    ),
    (
        "cmp-step-0",
        lambda: R.compare_reduction(step=0),
        LspumpError,
        r"step \(the relative FCV area change\) must be .*, got 0",
    ),
    (
        "cmp-keep-2",
        lambda: R.compare_reduction(keep_fraction=2),
        LspumpError,
        r"keep_fraction must be .*, got 2",
    ),
    (
        "cmp-scen-bogus",
        lambda: R.compare_reduction(scenarios=("nosuch",)),
        LspumpError,
        r"unknown parameter set 'nosuch' \(not a built-in set nor a \.toml file\); built-in",
    ),
    (
        "cmp-tmeasure-gt-tosc",
        lambda: R.compare_reduction(t_osc=1.0, t_measure=2.0),
        LspumpError,
        r"t_measure must be .*, got 2\.0",
    ),
    (
        "cyc-empty",
        lambda: E.parse_cycle(""),
        LspumpError,
        r"work cycle: no \[cycle\] table \(it names the cycle and says where its numbers",
    ),
    (
        "cyc-garbage",
        lambda: E.parse_cycle("[[[["),
        LspumpError,
        r"work cycle:1: not valid TOML: Invalid initial character for a key part \(at line",
    ),
    (
        "cyc-file-missing",
        lambda: E.load_cycle("none.toml"),
        LspumpError,
        r"work cycle none\.toml: not found",
    ),
    (
        "cyc-path-int",
        lambda: E.load_cycle(5),
        LspumpTypeError,
        r"work cycle: expected a \.toml file path, got 5",
    ),
    (
        "ceff-cycle-missing",
        lambda: E.cycle_efficiency(p, "nosuch.toml"),
        LspumpError,
        r"work cycle nosuch\.toml: not found",
    ),
    (
        "ceff-params-str",
        lambda: E.cycle_efficiency("nosuchset", "/work/main/examples/cycles/duty_step_ramp.toml"),
        LspumpError,
        r"unknown parameter set 'nosuchset' \(not a built-in set nor a \.toml file\);",
    ),
    (
        "account-sim-str",
        lambda: E.account("sim"),
        LspumpTypeError,
        r"account: expected a SimulationResult \(lspump\.simulate\(\.\.\.\)\), got str",
    ),
    (
        "fmu-suffix",
        lambda: X.build_fmu(p, "x.txt"),
        LspumpError,
        r"FMU file x\.txt: use a \.fmu suffix",
    ),
    (
        "fmu-version",
        lambda: X.build_fmu(p, "x.fmu", fmi_version="1.0"),
        LspumpError,
        r"fmi_version must be one of '2\.0', '3\.0', got '1\.0'; did you mean '3\.0' or '2\.0'\?",
    ),
    (
        "fmu-start",
        lambda: X.build_fmu(p, "x.fmu", start="hot"),
        LspumpError,
        r"start must be .*, got 'hot'",
    ),
    (
        "fmu-stop-0",
        lambda: X.build_fmu(p, "x.fmu", stop_time=0),
        LspumpError,
        r"stop_time must be .*, got 0",
    ),
    (
        "fmu-stop-nan",
        lambda: X.build_fmu(p, "x.fmu", stop_time=float("nan")),
        LspumpError,
        r"stop_time must be .*, got nan",
    ),
    (
        "fmu-id-bad",
        lambda: X.build_fmu(p, "x.fmu", model_identifier="1 bad id"),
        LspumpError,
        r"model_identifier '1 bad id' is not a C identifier \(letters, digits, _; not",
    ),
    (
        "fmu-id-int",
        lambda: X.build_fmu(p, "x.fmu", model_identifier=5),
        LspumpTypeError,
        r"model_identifier must be .*, got int",
    ),
    (
        "fmu-params-str",
        lambda: X.build_fmu("thesis", "x.fmu"),
        LspumpTypeError,
        r"build_fmu: params must be .*, got str",
    ),
    (
        "run-engine",
        lambda: C.run_campaign(SPEC, "st", engine="spark"),
        LspumpError,
        r"engine must be .*, got 'spark'",
    ),
    (
        "run-workers-0",
        lambda: C.run_campaign(SPEC, "st", workers=0),
        LspumpError,
        r"workers must be .*, got 0",
    ),
    (
        "run-window-0",
        lambda: C.run_campaign(SPEC, "st", engine="serial", window=0),
        LspumpError,
        r"window must be .*, got 0",
    ),
    (
        "run-progress-str",
        lambda: C.run_campaign(SPEC, "st", engine="serial", progress="x"),
        LspumpTypeError,
        r"run_campaign: progress must be callable progress\(done, total\)",
    ),
    (
        "run-timeout-0",
        lambda: C.run_campaign(SPEC, "st", scheduler="127.0.0.1:1", connect_timeout=0),
        LspumpError,
        r"connect_timeout must be .*, got 0",
    ),
    (
        "run-scheduler-int",
        lambda: C.run_campaign(SPEC, "st", scheduler=8786),
        LspumpTypeError,
        r"scheduler must be .*, got int",
    ),
    (
        "run-spec-int",
        lambda: C.run_campaign(5, "st"),
        LspumpTypeError,
        r"campaign spec: expected a \.toml file path, got 5",
    ),
    (
        "run-store-int",
        lambda: C.run_campaign(SPEC, 5, engine="serial"),
        LspumpTypeError,
        r"run_campaign: store must be .*, got 5",
    ),
    (
        "load-campaign-missing",
        lambda: C.load_campaign("nosuch"),
        LspumpError,
        r"campaign store nosuch: not found",
    ),
    ("wilson-neg", lambda: C.wilson_interval(-1, 5), LspumpError, r"k must be .*, got -1"),
    ("wilson-k-gt-n", lambda: C.wilson_interval(6, 5), LspumpError, r"k must be .*, got 6"),
    ("wilson-z-0", lambda: C.wilson_interval(1, 5, z=0), LspumpError, r"z must be .*, got 0"),
    ("wilson-float", lambda: C.wilson_interval(1.5, 5), LspumpTypeError, r"k must be .*, got 1\.5"),
    (
        "parse-spec-int",
        lambda: C.parse_spec(5),
        LspumpTypeError,
        r"parse_spec: text must be the TOML text \(str\), got int; read a file with",
    ),
    (
        "load-spec-missing",
        lambda: C.load_spec("none.toml"),
        LspumpError,
        r"campaign spec none\.toml: not found",
    ),
    (
        "app-eval-bogus-set",
        lambda: D.evaluate("nosuch"),
        LspumpError,
        r"unknown parameter set 'nosuch' \(not a built-in set nor a \.toml file\); built-in",
    ),
    (
        "app-eval-bogus-knob",
        lambda: D.evaluate("thesis", {"bogus": 1.0}),
        LspumpError,
        r"unknown design parameter\(s\) \['bogus'\]; sliders: \['A_o', 'K_AG', 'K_SV', 'V_L',",
    ),
    (
        "app-eval-nan",
        lambda: D.evaluate("thesis", {"K_AG": float("nan")}),
        LspumpError,
        r"parameter K_AG \(actuator viscous damping gain\) is nan; expected a finite number",
    ),
    (
        "app-eval-values-str",
        lambda: D.evaluate("thesis", "K_AG=1"),
        LspumpTypeError,
        r"evaluate: values must be .*, got str",
    ),
    ("app-serve-port-0", lambda: SV.serve("thesis", 0), LspumpError, r"port must be .*, got 0"),
    (
        "app-serve-port-str",
        lambda: SV.serve("thesis", "5006"),
        LspumpTypeError,
        r"port must be .*, got '5006'",
    ),
    (
        "app-serve-addr-int",
        lambda: SV.serve("thesis", 5006, 127),
        LspumpError,
        r"address must be .*, got 127",
    ),
    ("load-missing", _load_missing, LspumpError, r"nosuch\.json: not found"),
    (
        "bif-unknown-option",
        lambda: lspump.bifurcation_study(p, "K_AG", 1.0, 2.0, h_maxx=1),
        LspumpTypeError,
        r"unknown continuation option 'h_maxx'",
    ),
]


@pytest.mark.parametrize("case,call,exc,pattern", CASES, ids=[c[0] for c in CASES])
def test_bad_argument_named(tmp_path, monkeypatch, case, call, exc, pattern):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(exc, match=pattern):
        call()
    assert os.listdir(tmp_path) == []  # nothing written on the way


def test_type_errors_are_type_errors():
    """Every wrong-type case is also a plain TypeError (callers may catch Python's)."""
    typed = [call for _case, call, exc, _ in CASES if exc is LspumpTypeError]
    assert typed, "the suite has no wrong-type case"
    for call in typed:
        with pytest.raises(TypeError):
            call()


# ------------------------------------------------------------------ NumPy scalars accepted
def test_numpy_scalars_in_option_objects():
    s = ShootingOptions(segments=np.int64(3), tol=np.float32(1e-5), max_iter=np.int16(10))
    assert (s.segments, s.max_iter) == (3, 10) and type(s.segments) is int
    assert type(s.tol) is float and s.tol == pytest.approx(1e-5, rel=1e-6)
    c = ContinuationOptions(h0=np.float64(0.02), max_points=np.int32(50), segments=np.int64(4))
    assert (c.h0, c.max_points, c.segments) == (0.02, 50, 4) and type(c.max_points) is int
    h = HarmonicBalanceOptions(harmonics=np.int64(7), tol=np.float64(1e-8), events=np.bool_(False))
    assert (h.harmonics, h.tol, h.events) == (7, 1e-8, False) and type(h.harmonics) is int
    st = SettleOptions(t_max=np.float32(10.0))
    assert st.t_max == 10.0 and type(st.t_max) is float


def test_numpy_scalars_find_orbit():
    """The issue's case: find_orbit(p, segments=np.int64(2)) was refused."""
    orb = lspump.find_orbit(p2, segments=np.int64(2), tol=np.float32(1e-5))
    assert orb.converged and orb.options.segments == 2 and type(orb.options.segments) is int


def test_numpy_scalars_continuation():
    res = lspump.continuation(
        p, "K_AG", np.float64(1.0), np.float64(2.0), cycles=np.bool_(False), max_points=np.int64(20)
    )
    k = res.to_frame()["K_AG"] if "K_AG" in res.to_frame() else None
    assert k is None or (k.min() >= 1.0 - 1e-9 and k.max() <= 2.0 + 1e-9)


def test_numpy_scalars_scoreboard_designs_and_wilson():
    a = default_designs(np.int64(2), np.uint8(3))
    b = default_designs(2, 3)
    assert a == b and len(a) == 22  # 4 sets + 8 + 8 ranges + 2 random
    k, n, z = np.int64(3), np.int64(10), np.float64(1.959963984540054)
    lo, hi = C.wilson_interval(k, n, z)
    # the Wilson score interval in closed form
    ph = 3 / 10
    centre = (ph + z * z / 20) / (1 + z * z / 10)
    half = z / (1 + z * z / 10) * math.sqrt(ph * (1 - ph) / 10 + z * z / 400)
    assert (lo, hi) == pytest.approx((centre - half, centre + half), rel=1e-12)


def test_numpy_scalars_root_locus_and_sensitivity():
    rl = R.root_locus(p, {"K_AG": (np.float64(1.0), np.float64(5.0))}, n=np.int64(3))
    vals = np.asarray(
        rl.to_frame()["value"] if "value" in rl.to_frame() else rl.to_frame().iloc[:, 1]
    )
    assert np.unique(vals).size == 3
    s = lspump.eigen_sensitivity(p, keys=["K_AG"], rel_step=np.float64(1e-5))
    assert list(s.to_frame()["key"]) == ["K_AG"]


def test_numpy_scalars_campaign_engine(tmp_path):
    be = backend("serial", workers=np.int64(2))
    assert be.workers == 1
    run = C.run_campaign(
        SPEC, tmp_path / "st", engine="serial", window=np.int64(2), connect_timeout=np.float32(3.0)
    )
    assert run.n_computed == 4 and run.complete
