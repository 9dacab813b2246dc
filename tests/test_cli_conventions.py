"""One command-line convention (run from ctest: `cli_conventions`).

The bash completion script (tools/safeqp-completion.bash) offers exactly the subcommands
`safeqp --help` lists and the options each `safeqp SUBCOMMAND --help` lists, so it cannot
go stale silently; `--set PATH=VALUE` is on every subcommand that reads a scenario (qp,
map, run, and sweep for its base scenario); the man page builds with help2man.
"""
import json
import os
import re
import subprocess

import h5py
import numpy as np
import pytest

from cli_common import BIN, SRC, safeqp, tiny_scenario

BUILD = os.environ.get("SAFEQP_BUILD_DIR", "")
COMPLETION = os.path.join(SRC, "tools", "safeqp-completion.bash")


def complete(*words):
    """What the completion function offers after `safeqp WORDS...` (last word: being typed)."""
    script = (f"source {COMPLETION}; COMP_WORDS=(safeqp {' '.join(repr(w) for w in words)}); "
              f"COMP_CWORD={len(words)}; _safeqp; printf '%s\\n' \"${{COMPREPLY[@]}}\"")
    r = subprocess.run(["bash", "-c", script], capture_output=True, text=True, check=True)
    return set(r.stdout.split())


def help_subcommands():
    text = safeqp("--help").stdout
    listing = re.split(r"[Ss]ubcommands:\n", text, maxsplit=1)
    assert len(listing) == 2, text
    return {m.group(1) for m in re.finditer(r"^  ([a-z][a-z0-9_-]*)", listing[1], re.M)}


def help_options(cmd):
    """Every option name (short and long) of `safeqp CMD --help`."""
    text = safeqp(cmd, "--help").stdout
    names = set()
    for line in text.splitlines():
        m = re.match(r"^\s+(-[^\s]+(?:,\s?-[^\s]+)*)", line)
        if m:
            # CLI11 appends a flag's default: "--no-plots{false}".
            names.update(re.sub(r"\{.*\}$", "", n) for n in m.group(1).split(",") if n)
    return names


def test_completion_offers_every_subcommand_of_the_help():
    subs = help_subcommands()
    assert {"qp", "map", "run", "sweep", "merge", "compare"} <= subs
    offered = complete("") - {"-h", "--help", "--version"}
    assert offered == subs


@pytest.mark.parametrize("cmd", sorted(help_subcommands()) if os.access(BIN, os.X_OK) else [])
def test_completion_offers_every_option_of_each_subcommand(cmd):
    assert complete(cmd, "-") == help_options(cmd)


@pytest.mark.parametrize("cmd", ["qp", "map", "run", "sweep"])
def test_every_subcommand_reading_a_scenario_takes_set(cmd):
    assert "--set" in help_options(cmd)


def test_completion_completes_files_after_output(tmp_path):
    (tmp_path / "a_trace.h5").write_text("")
    assert complete("run", "x.yaml", "-o", str(tmp_path / "a_")) == {str(tmp_path / "a_trace.h5")}


TINY = tiny_scenario("0.5", model=False, rprf=False)

SWEEP = """base: tiny.yaml
axes:
  - {path: "safety.D_s", values: [0.65, 0.8]}
"""


def test_sweep_set_overrides_the_base_scenario_of_every_point(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY)
    (tmp_path / "sweep.yaml").write_text(SWEEP)
    plain, changed = tmp_path / "plain.h5", tmp_path / "set.h5"
    sets = ["simulation.duration=0.2", "agents[0].position=[-2, 1.5]"]
    safeqp("sweep", str(tmp_path / "sweep.yaml"), "-o", str(plain), "-q")
    safeqp("sweep", str(tmp_path / "sweep.yaml"), "-o", str(changed), "-q",
           *[x for s in sets for x in ("--set", s)])
    with h5py.File(plain, "r") as f:
        assert np.allclose(f["results/end_time"][...], 0.5)
        fp_plain = f["results"].attrs["fingerprint"]
        none = f["results"].attrs["base_sets"]  # An empty list: a null dataspace.
        assert isinstance(none, h5py.Empty) or len(none) == 0
    with h5py.File(changed, "r") as f:
        g = f["results"]
        assert np.allclose(g["end_time"][...], 0.2)
        final = g["final_position"][...]
        d_s = g["param/0"][...]
        assert [x.decode() if isinstance(x, bytes) else x for x in g.attrs["base_sets"]] == sets
        assert g.attrs["fingerprint"] != fp_plain  # A different sweep: never mixed on resume.
    # Each point equals `run` of the base with the same overrides, then the point's own.
    for k, v in enumerate(d_s):
        r = safeqp("run", str(tmp_path / "tiny.yaml"), "-o", str(tmp_path / f"one{k}.h5"),
                   "--json", *[x for s in sets for x in ("--set", s)], "--set", f"safety.D_s={v}")
        runs = json.loads(r.stdout)["runs"]
        assert np.allclose(final[k], runs[0]["final_position"], rtol=0, atol=1e-12)


def test_sweep_set_refuses_an_axis_path_and_a_bad_path(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY)
    (tmp_path / "sweep.yaml").write_text(SWEEP)
    r = safeqp("sweep", str(tmp_path / "sweep.yaml"), "-o", str(tmp_path / "o.h5"),
               "--set", "safety.D_s=0.7", ok=(2,))
    assert "--set safety.D_s=0.7" in r.stderr and "axis" in r.stderr
    r = safeqp("sweep", str(tmp_path / "sweep.yaml"), "-o", str(tmp_path / "o.h5"),
               "--set", "safety.nope=1", ok=(2,))
    assert "safety.nope" in r.stderr
    assert not (tmp_path / "o.h5").exists()


def test_the_man_page_builds():
    if os.environ.get("SAFEQP_HAS_HELP2MAN") != "1":
        pytest.skip("help2man was not found when the build was configured (Debian package "
                    "help2man); no man page")
    # Built by the default build (target safeqp_man, in ALL); not rebuilt here, since
    # that could relink the safeqp other tests are running.
    page = os.path.join(BUILD, "apps", "safeqp.1")
    assert os.path.exists(page), f"{page} missing: build the target safeqp_man"
    text = open(page).read()
    assert text.startswith(".\\\"") or text.startswith(".TH")
    assert re.search(r"^\.TH SAFEQP \"1\"", text, re.M)
    for cmd in help_subcommands():
        assert f'.SS "safeqp {cmd}"' in text, cmd
    assert "\\-\\-set" in text or "--set" in text
    # An installable page: no path into this build or source tree.
    assert BIN not in text and os.path.abspath(SRC) + "/" not in text
    r = subprocess.run(["man", "-l", "-P", "cat", page], capture_output=True, text=True,
                       env={**os.environ, "MANWIDTH": "100"})
    if r.returncode == 0:  # man(1) present: the page renders.
        assert "SUBCOMMANDS" in r.stdout
