"""The Python tools as a package (post/pyproject.toml) and the bin/ launchers.

A copy of post/ is pip-installed without the network (--no-index --no-deps --no-build-isolation:
the setuptools of .venv builds it) into a fresh venv that sees .venv's numpy, h5py, scipy and
matplotlib through a .pth file and nothing of the checkout; its shearcell-post and
shearcell-sweep then run from a directory outside the checkout with no PYTHONPATH.  A launcher
copied into a tree without .venv says which command creates it.  About 10 s in all."""

import json
import os
import re
import shutil
import subprocess
import sys
import sysconfig

import pytest

from h5synth import write_run
from helpers import POST, REPO

try:  # Python >= 3.11
    import tomllib
except ImportError:  # pragma: no cover
    tomllib = None

SHEARCELL = os.path.join(REPO, "bin", "shearcell")
LAUNCHERS = [os.path.join(REPO, "bin", f"shearcell-{t}") for t in ("post", "sweep")]


def _env(**extra):
    """The test's environment without what points into the checkout (run_all.sh sets PYTHONPATH)."""
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env.update(MPLBACKEND="Agg", OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", **extra)
    return env


def _run(cmd, cwd, **kw):
    return subprocess.run([str(c) for c in cmd], cwd=cwd, capture_output=True, text=True, timeout=300, **kw)


@pytest.fixture(scope="module")
def venv(tmp_path_factory):
    """A venv holding `pip install ./post` (from a copy, so the checkout gets no build/ or egg-info)."""
    tmp = tmp_path_factory.mktemp("packaging")
    src = tmp / "post"
    shutil.copytree(POST, src, ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info"))
    env = tmp / "venv"
    p = _run([sys.executable, "-m", "venv", "--without-pip", env], tmp, env=_env())
    assert p.returncode == 0, p.stderr
    py = env / "bin" / "python"
    site = _run([py, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp, env=_env())
    # after its own site-packages the new venv sees .venv's: numpy, h5py, ..., pip and setuptools
    deps = sorted({sysconfig.get_paths()[k] for k in ("purelib", "platlib")})
    with open(os.path.join(site.stdout.strip(), "_shearcell_test_deps.pth"), "w") as f:
        f.write("".join(d + "\n" for d in deps))
    p = _run([py, "-m", "pip", "install", "-q", "--disable-pip-version-check", "--no-index", "--no-deps",
              "--no-build-isolation", src], tmp, env=_env())
    assert p.returncode == 0, p.stdout + p.stderr
    outside = tmp / "elsewhere"
    outside.mkdir()
    return env, outside


def test_installed_packages_and_metadata(venv):
    env, outside = venv
    code = ("import importlib.metadata as m, json, shearcell_post, shearcell_sweep\n"
            "from shearcell_sweep import spec\n"
            "d = m.distribution('shearcell-tools')\n"
            "print(json.dumps({'files': [shearcell_post.__file__, shearcell_sweep.__file__],"
            " 'version': d.version, 'requires': d.requires,"
            " 'scripts': sorted(e.name for e in d.entry_points if e.group == 'console_scripts'),"
            " 'root': spec.repo_root(), 'post': spec.post_command()}))")
    p = _run([env / "bin" / "python", "-c", code], outside, env=_env())
    assert p.returncode == 0, p.stderr
    got = json.loads(p.stdout)
    for f in got["files"]:
        assert f.startswith(str(env)) and not f.startswith(REPO + os.sep), f
    assert got["version"] == "0.1.0"
    assert {re.split(r"[<>=; ]", r)[0] for r in got["requires"]} >= {"numpy", "h5py", "scipy", "matplotlib"}
    assert got["scripts"] == ["shearcell-post", "shearcell-sweep"]
    # an installed sweep tool is no checkout: it runs the shearcell-post installed beside it
    assert got["root"] is None and got["post"][1:] == ["-m", "shearcell_post"]


def test_installed_commands_help_and_version(venv):
    env, outside = venv
    for tool in ("shearcell-post", "shearcell-sweep"):
        p = _run([env / "bin" / tool, "--help"], outside, env=_env())
        assert p.returncode == 0 and "usage:" in p.stdout, p.stderr
        p = _run([env / "bin" / tool, "--version"], outside, env=_env())
        assert p.returncode == 0 and p.stdout.strip().endswith("0.1.0"), p.stdout + p.stderr


def test_installed_post_summary(venv):
    env, outside = venv
    write_run(outside / "run", periods=4)
    p = _run([env / "bin" / "shearcell-post", "summary", "run", "--json"], outside, env=_env())
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    assert s["mode"] == "oscillatory" and s["n_periods"] == 4 and isinstance(s["eta_prime"], float)


@pytest.mark.skipif(not os.access(SHEARCELL, os.X_OK), reason="bin/shearcell not built (make all)")
def test_installed_sweep_finds_shearcell_on_path(venv, tmp_path):
    """Installed, shearcell-sweep takes the simulator from the PATH (here a link to bin/shearcell)."""
    env, _ = venv
    tools = tmp_path / "tools"
    tools.mkdir()
    os.symlink(SHEARCELL, tools / "shearcell")
    (tmp_path / "s.ini").write_text("[sweep]\nname = s\nout = out\n\n[grid]\nJ = 0.1, 0.05\n\n"
                                    "[set]\nsystem.n_discs = 200\nsystem.length_x = 16\nrun.strain = 0.1\n")
    path = f"{env / 'bin'}{os.pathsep}{tools}{os.pathsep}/usr/bin:/bin"
    p = _run(["shearcell-sweep", "expand", "s.ini"], tmp_path, env=_env(PATH=path))
    assert p.returncode == 0, p.stderr
    out = tmp_path / "out"
    assert (out / "sweep.json").is_file()
    cfgs = [d for d in os.listdir(out) if os.path.isfile(out / d / "config.ini")]
    assert len(cfgs) == 2, os.listdir(out)
    # without a simulator anywhere: a clear message, exit 2
    p = _run(["shearcell-sweep", "expand", "s.ini", "--out", "out2"], tmp_path,
             env=_env(PATH=f"{env / 'bin'}{os.pathsep}/usr/bin:/bin"))
    assert p.returncode == 2 and "SHEARCELL_BIN" in p.stderr, p.stderr


def test_requirements_repeat_pyproject():
    """post/requirements.txt (.venv) holds the package's dependencies and test extra, same bounds;
    one version in both packages and the simulator."""
    if tomllib is None:
        pytest.skip("tomllib needs Python >= 3.11")
    with open(os.path.join(POST, "pyproject.toml"), "rb") as f:
        proj = tomllib.load(f)["project"]
    with open(os.path.join(POST, "requirements.txt")) as f:
        reqs = {ln.strip() for ln in f if ln.strip() and not ln.startswith("#")}
    want = set(proj["dependencies"]) | set(proj["optional-dependencies"]["test"])
    assert want <= reqs, want - reqs
    assert {r.split(">")[0] for r in reqs - want} == {"setuptools"}
    import shearcell_post
    import shearcell_sweep
    with open(os.path.join(REPO, "include", "version.h")) as f:
        c_version = re.search(r'#define SHEARCELL_VERSION "([^"]+)"', f.read()).group(1)
    assert shearcell_post.__version__ == shearcell_sweep.__version__ == c_version


@pytest.mark.skipif(not all(os.path.isfile(x) for x in LAUNCHERS), reason="bin/ launchers not written (make all)")
def test_launcher_without_venv_names_the_command(tmp_path):
    """A checkout without .venv: the launcher says which command creates it and exits 2; with a
    .venv (here a link to the one running the tests) it runs the package of the checkout's post/."""
    (tmp_path / "bin").mkdir()
    for x in LAUNCHERS:
        shutil.copy2(x, tmp_path / "bin")
    for tool in ("post", "sweep"):
        p = _run([tmp_path / "bin" / f"shearcell-{tool}", "--version"], tmp_path, env=_env())
        assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
        assert p.stdout == ""
        assert f"shearcell-{tool}:" in p.stderr and str(tmp_path / ".venv" / "bin" / "python") in p.stderr
        assert "make deps" in p.stderr and "bash run/install-deps.sh" in p.stderr
        assert "pip install" in p.stderr
    os.symlink(sys.prefix, tmp_path / ".venv")  # the venv running the tests
    os.symlink(POST, tmp_path / "post")
    for tool in ("post", "sweep"):
        p = _run([tmp_path / "bin" / f"shearcell-{tool}", "--version"], "/", env=_env())
        assert p.returncode == 0 and p.stdout.strip() == f"shearcell-{tool} 0.1.0", p.stdout + p.stderr
