"""`paper` on synthetic extract records: every figure in PNG and PDF, points not
in steady state left out of the fits, missing figures listed in paper.json,
the table's deviation column."""

import csv
import json
import math
import re

import numpy as np
import pytest

from h5synth import write_run
from helpers import cli
from shearcell_post import extract, published
from shearcell_post.fits import power_fit

SPP = 60
FIGS = ("timeseries", "lissajous", "eta_phi", "phi_J", "mu_J", "mu_components", "viscous_fraction",
        "Z_J", "Zs_chis", "fabric")
JP = (5e-4, 1e-3, 2e-3, 3e-3, 6e-3, 2e-2)   # J' of each group (J' = (pi/4) J at constant P)
GAMMA0 = (10.0, 0.33, 0.033, 0.0033)


def _alt(k, n_block):
    """+1, -1 per error block: block-to-block scatter without a drift."""
    return np.where((k // n_block) % 2 == 0, 1.0, -1.0)


def laws(g0, jp):
    """Synthetic truth: the published laws, shifted with gamma_0 like the study."""
    small = g0 is not None and g0 <= 0.05
    phi_c = 0.835 if small else 0.812
    mu_c = published.mu_c(g0)[0]
    Z_c = 3.18 * (1 - 0.1 * math.tanh(0.53 / g0)) if g0 else 3.18
    delta = 0.0 if g0 is None else math.atan(0.01 / g0)   # elastic phase angle grows as gamma_0 falls
    return {"phi": phi_c - 0.79 * jp ** 0.5, "mu": mu_c + 2.5 * jp ** 0.5, "Z": Z_c - 5.2 * jp ** 0.41,
            "delta": delta}


def osc_run(d, g0, jp, mu_p=0.4, drift=False, phi_override=None):
    J = jp / (math.pi / 4)
    t = laws(g0, jp)

    def fields(s):
        k = np.arange(s["n"])
        a = _alt(k, SPP)
        P = 1.0 + 0.003 * a
        m = t["mu"] / (math.pi / 4)
        th = s["theta"]
        mu_t = m * (math.cos(t["delta"]) * np.cos(th) + math.sin(t["delta"]) * np.sin(th))
        phi = np.full(s["n"], phi_override or t["phi"]) + 2e-4 * a
        H = 30.0 + 0.01 * a + (0.5 * k / s["n"] if drift else 0.0)
        Z = t["Z"] + 0.005 * a
        return {"P": P, "sigma_xy": mu_t * P * (1 + 0.002 * a), "phi": phi, "Z": Z, "Z_s": (0.2 + 0.001 * a) * Z,
                "H": H}

    write_run(d, gamma0=g0, J=J, mu_p=mu_p, n_discs=500, periods=4, samples_per_period=SPP, fields=fields)


def steady_run(d, jp, mu_p=0.4):
    t = laws(None, jp)

    def fields(s):
        k = np.arange(s["n"])
        a = _alt(k, 100)
        P = 1.0 + 0.003 * a
        Z = t["Z"] + 0.005 * a
        return {"P": P, "sigma_xy": t["mu"] * P * (1 + 0.002 * a), "phi": t["phi"] + 2e-4 * a, "Z": Z,
                "Z_s": (0.2 + 0.001 * a) * Z, "H": 30.0 + 0.01 * a}

    write_run(d, "steady", J=jp, mu_p=mu_p, n_discs=500, samples=1200, pre_samples=20, fields=fields)


def make_records(tmp, unsteady=True):
    """Synthetic campaign (mu_p = 0.4: steady + 4 amplitudes x 6 J'; one point
    at gamma_0 = 0.33 drifting with an absurd phi; mu_p = 0: one steady point)
    extracted into tmp/small. -> SMALLDIR."""
    small = tmp / "small"
    runs = tmp / "runs"
    i = 0
    for jp in JP:
        steady_run(runs / f"st{i}", jp)
        i += 1
        for g0 in GAMMA0:
            osc_run(runs / f"o{i}", g0, jp)
            i += 1
    if unsteady:
        osc_run(runs / "bad", 0.33, 1.5e-3, drift=True, phi_override=0.95)
    steady_run(runs / "f0", 3e-3, mu_p=0.0)
    for d in sorted(runs.iterdir()):
        # error blocks of single periods (as at gamma_0 >= 0.25): 4 synthetic periods suffice
        name, rec, ts = extract.build(str(d), block_strain=1e-3 if d.name[0] in "ob" else 1.0)
        extract.write(name, rec, ts, str(small))
    return small


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("paper")
    small = make_records(tmp)
    out = tmp / "out"
    out.mkdir()
    (out / "mu0_timeseries.png").write_bytes(b"left by an earlier call")   # no data now: removed
    p = cli("paper", small, "-o", out, "--format", "png,pdf")
    assert p.returncode == 0, p.stderr
    return {"small": small, "out": out, "proc": p, "json": json.loads((out / "paper.json").read_text())}


def _check(path, magic):
    assert path.is_file(), path
    data = path.read_bytes()
    assert len(data) > 1000 and data.startswith(magic), path


def test_every_figure_png_pdf(campaign):
    out = campaign["out"]
    for f in FIGS:
        _check(out / f"mu0.4_{f}.png", b"\x89PNG")
        _check(out / f"mu0.4_{f}.pdf", b"%PDF")
        # no creation date: the committed figures change only when their records do
        assert b"/CreationDate" not in (out / f"mu0.4_{f}.pdf").read_bytes()
    made = {f["name"] for f in campaign["json"]["figures"] if f["made"]}
    assert {f"mu0.4_{f}" for f in FIGS} <= made
    listed = set(campaign["proc"].stdout.split())
    assert str(out / "mu0.4_lissajous.pdf") in listed and str(out / "paper-table.md") in listed


def test_missing_figures_and_gaps_are_said(campaign):
    figs = {f["name"]: f for f in campaign["json"]["figures"]}
    # mu_p = 0 has one steady point: no oscillatory figure, but flow-curve and fabric figures
    for f in ("timeseries", "lissajous", "mu_components", "viscous_fraction"):
        assert figs[f"mu0_{f}"]["made"] is False and figs[f"mu0_{f}"]["status"] == "not made: no data"
        assert f"mu0_{f}" in campaign["json"]["figures_not_made"]
        assert not (campaign["out"] / f"mu0_{f}.png").exists()
    assert "removed" in campaign["proc"].stderr and "mu0_timeseries.png" in campaign["proc"].stderr
    assert figs["mu0_phi_J"]["made"] and figs["mu0_fabric"]["made"]
    # gamma_0 = 3.3, 1 and 0.1 are not in the synthetic campaign: said on the figures that need them
    notes = " ".join(figs["mu0.4_phi_J"]["notes"])
    assert "gamma_0 = 3.3" in notes and "gamma_0 = 1" in notes and "gamma_0 = 0.1" in notes
    assert "not made: no data" in campaign["proc"].stderr


def test_unsteady_point_drawn_but_not_fitted(campaign):
    js = campaign["json"]
    bad = [p for p in js["points"] if not p["steady_state"]]
    assert len(bad) == 1 and bad[0]["gamma0"] == 0.33 and bad[0]["in_fits"] is False
    name = bad[0]["name"]
    figs = {f["name"]: f for f in js["figures"]}
    assert name in figs["mu0.4_phi_J"]["points_not_steady"]
    grp = next(g for g in js["fits"]["jamming_and_tanh"]["groups"]
               if g["mu_p"] == 0.4 and g["gamma0"] == 0.33 and g["mode"] == "oscillatory")
    f = grp["fits"]["phi"]
    assert f["ok"] and f["n_points"] == sum(1 for j in JP if j < 1e-2)   # the 5 steady ones, not 6
    # the same fit on the steady points alone; with phi = 0.95 included it would differ
    recs = [json.loads(p.read_text()) for p in campaign["small"].glob("mu0.4_g0.33_*.json")]
    steady = [r for r in recs if r["steady_state"] and r["J_prime"] < 1e-2]
    ref = power_fit([r["J_prime"] for r in steady], [r["phi"] for r in steady],
                    [r["phi_err"] for r in steady], "phi")
    assert f["params"]["phi_c"] == pytest.approx(ref["params"]["phi_c"], rel=1e-9)
    every = [r for r in recs if r["J_prime"] < 1e-2]
    assert len(every) == len(steady) + 1
    with_bad = power_fit([r["J_prime"] for r in every], [r["phi"] for r in every],
                         [r["phi_err"] for r in every], "phi")
    assert not with_bad["ok"] or abs(with_bad["params"]["phi_c"] - f["params"]["phi_c"]) > 1e-3
    assert f["params"]["phi_c"] == pytest.approx(0.812, abs=2e-3)


def test_fits_recover_the_synthetic_truth(campaign):
    fits = campaign["json"]["fits"]["jamming_and_tanh"]
    t = next(x for x in fits["tanh"] if x["mu_p"] == 0.4)
    assert t["mu"]["ok"] and t["mu"]["n_points"] == 5
    assert t["mu"]["params"]["k_1"] == pytest.approx(0.29, abs=0.03)
    small = next(g for g in fits["groups"] if g["mu_p"] == 0.4 and g["gamma0"] == 0.0033)
    assert small["fits"]["phi"]["params"]["phi_c"] == pytest.approx(0.835, abs=2e-3)
    comp = {(c["gamma0"]): c for c in campaign["json"]["fits"]["mu_prime_mu_dprime_limits"] if c["mu_p"] == 0.4}
    # mu'' grows as gamma_0 falls (synthetic phase angle atan(0.01/gamma_0))
    assert comp[0.0033]["mu_dprime"]["c"] > comp[0.33]["mu_dprime"]["c"] > comp[10.0]["mu_dprime"]["c"]


def test_table_deviation_is_value_minus_published_over_error(campaign):
    out = campaign["out"]
    rows = list(csv.DictReader((out / "paper-table.csv").open()))
    st = [r for r in rows if r["mode"] == "steady" and r["mu_p"] == "0.4" and float(r["J_prime"]) < 1e-2]
    assert st
    for r in st:
        J, phi, err = float(r["J_prime"]), float(r["phi"]), float(r["phi_err"])
        assert float(r["phi_published"]) == pytest.approx(0.812 - 0.79 * J ** 0.5, rel=1e-12)
        assert float(r["phi_dev"]) == pytest.approx((phi - float(r["phi_published"])) / err, rel=1e-9)
    # small amplitudes are not compared with the steady laws
    assert all(r["phi_dev"] == "" for r in rows if r["gamma0"] in ("0.33", "0.033", "0.0033"))
    fits = list(csv.DictReader((out / "paper-fits.csv").open()))
    k1 = next(f for f in fits if f["parameter"] == "k_1" and f["mu_p"] == "0.4")
    v, e = float(k1["value"]), float(k1["error"])
    assert float(k1["deviation"]) == pytest.approx((v - 0.29) / math.hypot(e, 0.03), rel=1e-9)
    md = (out / "paper-table.md").read_text()
    assert "## mu_p = 0.4" in md and "| gamma_0 |" in md and "k_1" in md and "**no**" in md


def test_constructed_deviation_in_markdown(tmp_path):
    """One steady point at J = 4e-3 with a known phi and error: the Markdown's dev cell."""
    from shearcell_post.paper_table import deviation, fmt_dev, fmt_pm
    J = 4e-3
    pub = float(published.phi_ref(J))
    assert deviation(pub + 0.006, 0.002, pub) == pytest.approx(3.0)
    assert deviation(0.80, 0.003, 0.812, 0.004) == pytest.approx(-0.012 / 0.005)
    assert deviation(0.8, None, 0.812) is None
    assert fmt_dev(-3.2) == "**-3.2**" and fmt_dev(1.04) == "+1.0"
    assert fmt_pm(0.81234, 0.0012) == "0.8123 ± 0.0012"
    assert fmt_pm(3.1e-3, 2.2e-5) == "(3.100 ± 0.022)e-3"


def test_paper_without_records_is_bad_input(tmp_path):
    (tmp_path / "empty").mkdir()
    p = cli("paper", tmp_path / "empty", "-o", tmp_path / "o")
    assert p.returncode == 2 and "no extract record" in p.stderr


def test_records_of_two_schemes_are_refused(campaign, tmp_path):
    """The study pools every record of a (mu_p, gamma_0) in its fits: a lubricated record among
    overdamped ones (results/ holds both campaigns) is refused by name, and nothing is written."""
    lub = tmp_path / "lub"
    lub.mkdir()
    src = sorted(campaign["small"].glob("*.json"))[0]
    rec = json.loads(src.read_text())
    rec["scheme"] = "lubrication"
    rec["extract"]["name"] = "lub_" + rec["extract"]["name"]
    (lub / ("lub_" + src.name)).write_text(json.dumps(rec))
    p = cli("paper", campaign["small"], lub, "-o", tmp_path / "o")
    assert p.returncode == 2 and "more than one integrator.scheme" in p.stderr, p.stderr
    assert "lubrication: 1" in p.stderr and f"lub_{src.name}" in p.stderr
    assert not (tmp_path / "o").exists()
    assert cli("paper", lub, "-o", tmp_path / "o").returncode == 0  # one scheme alone is a study


def test_quasi_steady_structure_follows_the_cycle(tmp_path):
    """A gamma_0 = 10 point whose phi and Z follow the steady laws at the instantaneous
    J(t) = |gdot|/P(t) through the cycle (P swinging +-40 % with the rate): the table's
    quasi-steady columns equal its averages (the same weights over periodic data), while
    the laws at J' miss them by many errors (the reversals, dense and weighted like the
    fastest shearing, pull the averages above the law at J')."""
    from shearcell_post import paper, paper_table
    g0, J = 10.0, 4e-3

    def fields(s):
        k = np.arange(s["n"])
        c = np.abs(np.cos(s["theta"]))
        P = 0.6 + 0.8 * c
        Jt = J * c / P
        a = _alt(k, SPP)
        return {"P": P, "sigma_xy": published.mu_ref(Jt) * P * np.sign(np.cos(s["theta"])),
                "phi": published.phi_ref(Jt) + 1e-5 * a, "Z": published.Z_ref(Jt) + 1e-4 * a,
                "Z_s": 0.2 * published.Z_ref(Jt), "H": 30.0 + 0.01 * a}

    write_run(tmp_path / "run", gamma0=g0, J=J, mu_p=0.4, n_discs=500, periods=4, samples_per_period=SPP,
              fields=fields)
    name, rec, ts = extract.build(str(tmp_path / "run"), block_strain=1e-3)
    extract.write(name, rec, ts, str(tmp_path / "small"))
    (r,) = paper.load([str(tmp_path / "small")])
    row = paper_table.point_row(r)
    for k, q in (("phi", "phi"), ("Z", "Z")):
        assert row[f"{k}_quasi_steady"] == pytest.approx(row[q], abs=3e-5 if k == "phi" else 3e-4)
        assert abs(row[f"{k}_quasi_steady_dev"]) < 3
        assert row[f"{k}_published"] < row[q] - 10 * row[q + "_err"]
    md = paper_table.markdown(paper.Study([r]), [row], [])
    assert "Structure against the quasi-steady law" in md and f"{row['phi_quasi_steady']:.4g}" in md


def test_fabric_table_gives_the_figures_points_harmonics(campaign):
    """The synthetic fabric is two-fold along 135 deg relative to the shear (h5synth.FAB_A), mirrored
    with the shear: xi' keeps a_2 = FAB_A at 135 deg, xi loses it, and neither has a four- or
    six-fold part; the rows are the fabric figure's points (gamma_0 = 10, 0.33, 0.033, steady)."""
    md = (campaign["out"] / "paper-table.md").read_text()
    sec = md.split("### Fabric at J' ~ 0.003")[1].split("###")[0]
    rows = [r for r in sec.splitlines() if r.startswith("| ") and not r.startswith(("| gamma_0", "| ---"))]
    assert [r.split("|")[1].strip() for r in rows] == ["10", "0.33", "0.033", "steady"]
    import h5synth
    for r in rows[:3]:  # oscillatory: mirrored half-cycles
        cells = [c.strip() for c in r.split("|")[1:-1]]
        xi2, xi4, xi6, xp2, xp4, xp6 = cells[3:9]
        assert float(xp2.split()[0]) == pytest.approx(h5synth.FAB_A, abs=2e-3) and "(135°)" in xp2
        assert float(xi2.split()[0]) < 2e-3
        assert all(float(c.split()[0]) < 2e-3 for c in (xi4, xi6, xp4, xp6))


class _Point:
    def __init__(self, x, v, ok=True):
        self.x, self._v, self.ok = x, v, ok

    def val(self, q):
        return (self._v, 0.01) if q == "mu_abs" else (None, None)


def test_equal_J_interpolates_in_log_J_and_never_extrapolates():
    from shearcell_post import paper_table
    pts = [_Point(1e-4, 0.2), _Point(1e-2, 0.4), _Point(3e-3, 9.9, ok=False)]  # the unsteady one is skipped
    v, e = paper_table.at_equal_J(pts, 1e-3, "mu_abs")
    assert v == pytest.approx(0.3, rel=1e-12)  # half way in log J'
    assert e == pytest.approx(0.01 / 2 ** 0.5)  # independent errors: 0.5 e in quadrature, twice
    assert paper_table.at_equal_J(pts, 5e-5, "mu_abs") == (None, None)
    assert paper_table.at_equal_J(pts, 2e-2, "mu_abs") == (None, None)
    assert paper_table.at_equal_J(pts, 1e-3, "phi") == (None, None)


def test_equal_J_table_in_the_markdown(campaign):
    md = (campaign["out"] / "paper-table.md").read_text()
    sec = md.split("### At equal J' (no fit)")[1].split("###")[0]
    lines = sec.splitlines()
    cells = lambda r: [c.strip() for c in re.split(r"(?<!\\)\|", r)]  # split at the unescaped pipes
    header = cells(next(r for r in lines if r.startswith("| gamma_0 |")))
    row = cells(next(r for r in lines if r.startswith("| 10 |")))
    # the synthetic gamma_0 = 10 group has a point at J' = 1e-3 exactly: |mu*| there is its law's value
    mu = float(row[header.index("\\|mu*\\| at 0.001")].split("±")[0])
    assert mu == pytest.approx(laws(10.0, 1e-3)["mu"], rel=2e-3)


def test_c_panel_scales_to_the_steady_exponent_fits():
    # a free-exponent fit with a huge error (an undetermined exponent) must not flatten the panel:
    # the axis follows the steady-exponent values, the free ones are drawn open beside them
    import matplotlib.pyplot as plt
    from shearcell_post import paper_figures

    class Study:
        def groups(self, mu_p):
            return [None, 10.0, 0.033]
    steady_n = {None: (0.256, 0.004), 10.0: (0.266, 0.004), 0.033: (0.294, 0.006)}
    free = {10.0: (0.27, 0.01), 0.033: (0.0, 250.0)}
    fig, ax = plt.subplots()
    assert paper_figures._c_panel(ax, Study(), 0.4, steady_n.get, "y", get_free=free.get) == 3
    lo, hi = ax.get_ylim()
    assert 0.2 < lo < 0.252 and 0.30 < hi < 0.35
    xs = sorted(float(x) for line in ax.lines for x in np.atleast_1d(line.get_xdata()) if line.get_marker() not in
                (None, "None", ""))
    assert 0.033 in xs and 10.0 in xs and pytest.approx(0.033 * 1.15) in xs and pytest.approx(11.5) in xs
    plt.close(fig)
