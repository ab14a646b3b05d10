"""Command line: shearcell-post {summary,table,fit,plot,extract,paper}.

Exit codes: 0 success; 2 bad input (missing/truncated/unknown file, no whole
period, bad usage); 3 `summary --strict` on a run that is not in steady
state, or `fit` when every fit was refused; 1 internal error (set
SHEARCELL_POST_DEBUG=1 for the traceback).
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from . import __version__
from .io import BadInput

EXIT_BAD_INPUT = 2
EXIT_REFUSED = 3


def _err(msg):
    print(f"shearcell-post: {msg}", file=sys.stderr)


def _fmt(v, e=None):
    if v is None:
        return "null"
    s = f"{v:.6g}"
    if e is not None:
        s += f" +- {e:.2g}"
    return s


def _print_summary(s, out):
    osc = s["mode"] == "oscillatory"
    w = out.write
    w(f"run            {s['run']}  ({s['file']})\n")
    w(f"mode           {s['mode']}\n")
    w(f"inputs         J={s['J_input']:g} gamma0={s['gamma0']:g} mu_p={s['mu_p']:g} N={s['N']}\n")
    if osc:
        w(f"window         {s['n_periods']} whole period(s), strain_used={s['strain_used']:.6g}, "
          f"{s['n_samples_used']} samples\n")
    else:
        w(f"window         strain_used={s['strain_used']:.6g}, {s['n_samples_used']} samples, "
          f"{s['n_error_blocks']} error blocks\n")
    if s["trimmed"]:
        w(f"trimmed        yes: {s['trimmed_samples']} samples of a partial period not used\n")
    else:
        w("trimmed        no\n")
    w(f"steady_state   {'true' if s['steady_state'] else 'false'}"
      + ("" if s["steady_state"] else f"  ** NOT STEADY: {s['steady_state_reason']}") + "\n")
    from .summary import EXTRA_KEYS, OSC_KEYS, STEADY_KEYS
    for k in (OSC_KEYS if osc else STEADY_KEYS) + EXTRA_KEYS:
        w(f"{k:<14s} {_fmt(s[k], s.get(k + '_err'))}\n")
    h = s.get("harmonics")
    if h:
        w("harmonics      " + "  ".join(f"I{n}/I1={_fmt(h.get(f'I{n}_I1'))}" for n in (3, 5, 7, 9)) + "\n")
        w("chebyshev      " + "  ".join(f"{k}={_fmt(h.get(k))}" for k in ("e1", "e3", "v1", "v3")) + "\n")
        w("chebyshev(mu)  " + "  ".join(f"{k}={_fmt(h.get(k + '_mu'))}" for k in ("e1", "e3", "v1", "v3")) + "\n")
    f = s.get("fabric")
    if f:
        an = f["anisotropy"]
        for q in ("xi", "xi_prime", "fn_prime", "ft_prime"):
            a = an.get(q) or {}
            if a.get("a") is not None:
                w(f"fabric {q:<9s} a={a['a']:.4g} theta_c={a['theta_deg']:.4g} deg\n")
    for n in s["notes"]:
        w(f"note           {n}\n")


def cmd_summary(args):
    from .summary import summarize
    s = summarize(args.run, block_strain=args.block_strain, p_tol=args.p_tol, from_strain=args.from_strain)
    for n in s["notes"]:
        _err(f"note: {s['run']}: {n}")
    if not s["steady_state"]:
        _err(f"warning: {s['run']}: NOT in steady state: {s['steady_state_reason']}")
    if args.json:
        json.dump(s, sys.stdout, indent=1, allow_nan=False)
        sys.stdout.write("\n")
    else:
        _print_summary(s, sys.stdout)
    return EXIT_REFUSED if (args.strict and not s["steady_state"]) else 0


def cmd_table(args):
    from .io import write_table
    from .summary import TABLE_COLUMNS, summarize, table_row
    rows = []
    for run in args.runs:
        try:
            s = summarize(run, block_strain=args.block_strain, p_tol=args.p_tol, from_strain=args.from_strain)
        except BadInput as exc:
            if args.skip_bad:
                _err(f"skipped: {exc}")
                continue
            raise
        for n in s["notes"]:
            _err(f"note: {s['run']}: {n}")
        if not s["steady_state"]:
            _err(f"warning: {s['run']}: NOT in steady state: {s['steady_state_reason']}")
        rows.append(table_row(s))
    if not rows:
        raise BadInput("no usable run")
    if args.output:
        with open(args.output, "w", newline="") as fh:
            write_table(rows, TABLE_COLUMNS, fh)
        _err(f"wrote {len(rows)} row(s) to {args.output}")
    else:
        write_table(rows, TABLE_COLUMNS, sys.stdout)
    return 0


def _print_fit(res, out):
    w = out.write
    for g in res["groups"]:
        head = "steady" if g["mode"] == "steady" else f"gamma0={g['gamma0']:g}"
        w(f"mu_p={g['mu_p']:g} {head}: {g['n_runs']} run(s) with J' < {res['J_max']:g}\n")
        for kind, f in g["fits"].items():
            if f["ok"]:
                ps = "  ".join(f"{k}={v:.5g} +- {f['errors'][k]:.2g}" for k, v in f["params"].items())
                w(f"  {kind:<4s} {ps}  (n={f['n_points']}, chi2/dof={f['chi2_red']:.3g})\n")
            else:
                w(f"  {kind:<4s} {f['reason']}\n")
    for t in res["tanh"]:
        w(f"mu_p={t['mu_p']:g} across gamma0:\n")
        for kind in ("mu", "Z"):
            f = t[kind]
            if f["ok"]:
                ps = "  ".join(f"{k}={v:.5g} +- {f['errors'][k]:.2g}" for k, v in f["params"].items())
                w(f"  {kind:<4s} {ps}  (n={f['n_points']}, chi2/dof={f['chi2_red']:.3g})\n")
            else:
                w(f"  {kind:<4s} {f['reason']}\n")
    for e in res["excluded"]:
        w(f"excluded {e['run']}: {e['reason']}\n")


def cmd_fit(args):
    from .fits import fit_table
    from .io import read_table
    from .summary import sanitize
    rows = read_table(args.table)
    res = sanitize(fit_table(rows, include_unsteady=args.include_unsteady))
    if args.json:
        json.dump(res, sys.stdout, indent=1, allow_nan=False)
        sys.stdout.write("\n")
    else:
        _print_fit(res, sys.stdout)
    if res["n_fits_ok"] == 0:
        _err("no fit possible: every fit was refused (see the reasons above)")
        return EXIT_REFUSED
    return 0


def cmd_plot(args):
    from . import plots
    from .io import read_run, read_table
    from .summary import summarize, table_row
    formats = _formats(args.format)
    os.makedirs(args.output, exist_ok=True)
    rows, files, stems = [], [], set()
    for item in args.inputs:
        if os.path.isfile(item) and item.lower().endswith(".csv"):
            rows.extend(read_table(item))
            continue
        run = read_run(item)
        s = summarize(item, run=run)
        if not s["steady_state"]:
            _err(f"warning: {s['run']}: NOT in steady state: {s['steady_state_reason']}")
        stem = s["run"]
        i = 1
        while stem in stems:
            i += 1
            stem = f"{s['run']}_{i}"
        stems.add(stem)
        files += plots.run_figures(run, s, args.output, stem, formats)
        rows.append(table_row(s))
    if len(rows) > 1 or any(item.lower().endswith(".csv") for item in args.inputs):
        files += plots.collection_figures(rows, args.output, formats)
    for f in files:
        print(f)
    return 0


def cmd_extract(args):
    from . import extract
    done, seen = 0, {}
    for run in args.runs:
        try:
            name, rec, ts = extract.build(run, block_strain=args.block_strain, p_tol=args.p_tol,
                                          from_strain=args.from_strain, name_from=args.name)
        except BadInput as exc:
            if args.skip_bad:
                _err(f"skipped: {exc}")
                continue
            raise
        if name in seen:
            raise BadInput(f"{run} and {seen[name]} both give the name {name!r}; use --name dir")
        seen[name] = run
        if not rec["steady_state"]:
            _err(f"warning: {rec['run']}: NOT in steady state: {rec['steady_state_reason']}")
        for f in extract.write(name, rec, ts, args.output, force=args.force):
            print(f)
        done += 1
    if not done:
        raise BadInput("no usable run")
    return 0


def cmd_paper(args):
    from . import paper
    formats = _formats(args.format)
    targets = _float_list(args.ts_gamma0, "--ts-gamma0")
    res = paper.make(args.smalldirs, args.output, formats, ts_gamma0=targets, target_J=args.target_J,
                     J_factor=args.J_factor, log=_err)
    for f in res["files"]:
        print(f)
    return 0


def _formats(text):
    formats = [f.strip().lower() for f in text.split(",") if f.strip()]
    bad = [f for f in formats if f not in ("png", "pdf", "svg")]  # paper_figures.FORMATS
    if not formats or bad:
        raise BadInput(f"--format: unsupported format(s) {bad or text!r} (use png,pdf)")
    return formats


def _float_list(text, what):
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise BadInput(f"{what}: {text!r} is not a comma-separated list of numbers") from None
    if not vals or any(not v > 0 for v in vals):
        raise BadInput(f"{what}: {text!r}: give one or more positive numbers")
    return vals


def build_parser():
    p = argparse.ArgumentParser(prog="shearcell-post",
                                description="Post-processing of shearcell timeseries.h5 runs (docs/post.md).")
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    def common(sp):
        sp.add_argument("--block-strain", type=float, default=1.0,
                        help="steady runs: absolute strain per error block (default 1)")
        sp.add_argument("--p-tol", type=float, default=0.01,
                        help="tolerance floor for |<P> - P_ext| (default 0.01)")
        sp.add_argument("--from-strain", type=float, default=0.0, metavar="S",
                        help="skip the first S absolute strain of the measured stretch (steady: samples; "
                             "oscillatory: ceil(S/(4 gamma0)) whole periods), e.g. a drift before a "
                             "continued run reached steady state (default 0)")

    sp = sub.add_parser("summary", help="averages, errors, steady-state check, harmonics, fabric of one run")
    sp.add_argument("run", metavar="RUN_DIR", help="run directory holding timeseries.h5 (or the file)")
    sp.add_argument("--json", action="store_true", help="print JSON")
    sp.add_argument("--strict", action="store_true", help="exit 3 when the run is not in steady state")
    common(sp)
    sp.set_defaults(func=cmd_summary)

    sp = sub.add_parser("table", help="one CSV row per run")
    sp.add_argument("runs", metavar="RUN_DIR", nargs="+")
    sp.add_argument("-o", "--output", metavar="table.csv", help="output file (default stdout)")
    sp.add_argument("--skip-bad", action="store_true", help="skip unreadable runs instead of failing")
    common(sp)
    sp.set_defaults(func=cmd_table)

    sp = sub.add_parser("fit", help="jamming fits on a table")
    sp.add_argument("table", metavar="TABLE")
    sp.add_argument("--json", action="store_true")
    sp.add_argument("--include-unsteady", action="store_true",
                    help="also fit runs flagged steady_state = false")
    sp.set_defaults(func=cmd_fit)

    sp = sub.add_parser("plot", help="figures of runs or a table")
    sp.add_argument("inputs", metavar="RUN_DIR", nargs="+", help="run directories and/or table .csv files")
    sp.add_argument("-o", "--output", metavar="OUTDIR", default=".", help="output directory (default .)")
    sp.add_argument("--format", default="png,pdf", help="comma-separated formats (default png,pdf)")
    sp.set_defaults(func=cmd_plot)

    sp = sub.add_parser("extract", help="small committed-size records of runs (summary JSON + last periods CSV)")
    sp.add_argument("runs", metavar="RUN_DIR", nargs="+")
    sp.add_argument("-o", "--output", metavar="SMALLDIR", required=True, help="directory for the records")
    sp.add_argument("--name", choices=("params", "dir"), default="params",
                    help="record name: from mu_p, gamma0 (or steady), J input and N (params, default), "
                         "or the sweep and point directory name (dir)")
    sp.add_argument("--force", action="store_true", help="overwrite a record of another run with the same name")
    sp.add_argument("--skip-bad", action="store_true", help="skip unreadable runs instead of failing")
    common(sp)
    sp.set_defaults(func=cmd_extract)

    sp = sub.add_parser("paper", help="every figure and the table of the strain-amplitude study from records")
    sp.add_argument("smalldirs", metavar="SMALLDIR", nargs="+", help="directories written by extract")
    sp.add_argument("-o", "--output", metavar="OUTDIR", required=True)
    sp.add_argument("--format", default="png,pdf", help="comma-separated formats (default png,pdf)")
    sp.add_argument("--ts-gamma0", default="10,0.33,0.0033", metavar="LIST",
                    help="gamma0 values of the time-series figure (default 10,0.33,0.0033)")
    sp.add_argument("--target-J", type=float, default=3e-3, metavar="J",
                    help="J' of the time-series, Lissajous and fabric figures (default 3e-3)")
    sp.add_argument("--J-factor", type=float, default=3.0, metavar="F",
                    help="a point is used there if its J' is within a factor F of --target-J (default 3)")
    sp.set_defaults(func=cmd_paper)
    return p


def main(argv=None):
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except BadInput as exc:
        _err(f"error: {exc}")
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        return 0
    except OSError as exc:
        _err(f"error: {exc}")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        return 130
    except Exception as exc:  # noqa: BLE001 - never a traceback for users
        if os.environ.get("SHEARCELL_POST_DEBUG"):
            raise
        _err(f"internal error: {type(exc).__name__}: {exc} (set SHEARCELL_POST_DEBUG=1 for a traceback)")
        return 1
