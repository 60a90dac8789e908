"""tools/check_layers.py: the firmware's one-way layers (mk/layers.mk).

The checker is tried on small objects compiled here (a pair that uses each
other, a call up, a write into another module's part of the context, also
one through a call that takes a pointer to non-const), and
the project's configuration on the project's own objects: the controller's
files no longer call each other, and what is left is listed explicitly."""

from __future__ import annotations

import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TOOL = ROOT / "tools" / "check_layers.py"
CONFIG = ROOT / "tools" / "layers.toml"

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None or shutil.which("nm") is None,
                                reason="needs gcc and nm")


def _obj(tmp: Path, name: str, src: str) -> str:
    c = tmp / f"{name}.c"
    c.write_text(src)
    o = tmp / f"{name}.o"
    subprocess.run(["gcc", "-c", "-O0", str(c), "-o", str(o)], check=True)
    return str(o)


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, str(TOOL), *args], capture_output=True, text=True, check=False)


def _cfg(tmp: Path, text: str) -> str:
    p = tmp / "layers.toml"
    p.write_text(text)
    return str(p)


LAYERS = """
shared = ["app"]
[[layers]]
name = "low"
objects = ["leaf"]
[[layers]]
name = "high"
objects = ["a", "b"]
"""


def _three(tmp: Path, a_calls_b: bool = True, b_calls_a: bool = True, leaf_calls_a: bool = False) -> list[str]:
    return [
        _obj(tmp, "leaf", "int a_fn(void);\nint leaf_fn(void) { return %s; }\n" % ("a_fn()" if leaf_calls_a else "1")),
        _obj(tmp, "a", "int b_fn(void); int leaf_fn(void); int app;\n"
                       "int a_fn(void) { return %s + leaf_fn() + app; }\n" % ("b_fn()" if a_calls_b else "0")),
        _obj(tmp, "b", "int a_fn(void); extern int app;\nint b_fn(void) { return %s + app; }\n"
                       % ("a_fn()" if b_calls_a else "0")),
    ]


def test_a_pair_that_uses_each_other_fails_and_names_the_symbols(tmp_path: Path) -> None:
    proc = _run("--config", _cfg(tmp_path, LAYERS), *_three(tmp_path))
    assert proc.returncode == 1, proc.stdout
    assert "ERROR pair: a <-> b (a uses b_fn; b uses a_fn)" in proc.stdout
    # the shared context object `app` (defined in a, used by b) is not a use


def test_one_way_use_passes_and_an_expected_pair_is_known(tmp_path: Path) -> None:
    assert _run("--config", _cfg(tmp_path, LAYERS), *_three(tmp_path, b_calls_a=False)).returncode == 0
    cfg = _cfg(tmp_path, LAYERS + '[expected]\npairs = ["a <-> b"]\n')
    proc = _run("--config", cfg, *_three(tmp_path))
    assert proc.returncode == 0, proc.stdout
    assert "known pair: a <-> b" in proc.stdout


def test_a_stale_expected_entry_fails(tmp_path: Path) -> None:
    cfg = _cfg(tmp_path, LAYERS + '[expected]\npairs = ["a <-> b"]\n')
    proc = _run("--config", cfg, *_three(tmp_path, b_calls_a=False))
    assert proc.returncode == 1
    assert "STALE pair: a <-> b" in proc.stdout


def test_a_call_up_and_an_unplaced_object_fail(tmp_path: Path) -> None:
    objs = _three(tmp_path, b_calls_a=False, leaf_calls_a=True)
    proc = _run("--config", _cfg(tmp_path, LAYERS), *objs)
    assert proc.returncode == 1
    assert "ERROR call up: leaf -> a (low uses high: a_fn)" in proc.stdout
    objs.append(_obj(tmp_path, "stray", "int stray_fn(void) { return 2; }\n"))
    proc = _run("--config", _cfg(tmp_path, LAYERS.replace('"leaf"]', '"leaf"]\n')), *_three(tmp_path, False, False),
                objs[-1])
    assert proc.returncode == 1
    assert "object stray is in no layer" in proc.stdout


CTX = """/*
 *   app.nav    app_nav.h         navigation
 *   app.mis    app_mission.h     mission
 *                                [app_store.c: restores it]
 *   app.cnt    (here)            counters
 */
"""


@pytest.mark.parametrize("stmt", [
    "app.nav.eta[k] = 0;", "app.nav.n += 2;", "++app.nav.n;", "app.nav.n--;",
    "memset(&app.nav, 0, sizeof app.nav);", "memcpy(app.nav.eta, src, 4);", "float *p = &app.nav.eta[0]; *p = 1;",
])
def test_a_write_into_another_modules_part_fails(tmp_path: Path, stmt: str) -> None:
    src = tmp_path / "src"
    src.mkdir()
    (tmp_path / "app_ctx.h").write_text(CTX)
    (src / "app_nav.c").write_text("void f(void) { app.nav.eta[0] = 1; app.cnt.rx++; }\n")
    (src / "app_store.c").write_text("void g(void) { app.mis.count = 3; }\n")
    (src / "app_mission.c").write_text("void h(void) {\n  /* app.nav.x = 1; a comment */\n"
                                       "  if (app.nav.n == 1) { app.cnt.rx = 0; }\n  const float *q = &app.nav.eta[0];\n}\n")
    objs = _three(tmp_path, b_calls_a=False)
    args = ["--config", _cfg(tmp_path, LAYERS), "--ctx", str(tmp_path / "app_ctx.h"), "--src-dir", str(src), *objs]
    ok = _run(*args)
    assert ok.returncode == 0, ok.stdout  # owners, the bracketed writer, reads, counters, comments, const pointers
    (src / "app_modes.c").write_text("void m(int k, const float *src) {\n  (void)k; (void)src;\n  " + stmt + "\n}\n")
    bad = _run(*args)
    assert bad.returncode == 1, bad.stdout
    assert "ERROR write: app_modes writes app.nav (may write it: app_nav; lines 3)" in bad.stdout


@pytest.mark.parametrize("where, call, writes", [
    ("app_modes", "leaf_reset(&app.nav.est);", True),              # a state machine's mutator on another's part
    ("app_modes", "x = leaf_step(&app.nav.est, 2, out);", True),   # the same inside an expression, more arguments
    ("app_modes", "leaf_fill(app.nav.eta);", True),                # an array member decays to a writable pointer
    ("app_modes", "x = leaf_peek(&app.nav.est);", False),          # a const pointer: a read
    ("app_modes", "(void)leaf_sum(app.nav.eta, 3);", False),       # a const array: a read
    ("app_modes", "leaf_fill(out);", False),                       # not the context
    ("app_store", "x = leaf_step(&app.mis.est, 1, app.nav.eta);", False),  # app_store.c may write mis; eta is const there
])
def test_a_write_through_a_call_into_another_modules_part_fails(tmp_path: Path, where: str, call: str,
                                                                 writes: bool) -> None:
    src = tmp_path / "src"
    inc = tmp_path / "inc"
    src.mkdir()
    inc.mkdir()
    (tmp_path / "app_ctx.h").write_text(CTX)
    # the small state machine's header, in a header folder (as firmware/include is)
    (inc / "leaf.h").write_text(
        "typedef struct { int n; } leaf_t;\n"
        "void leaf_reset(leaf_t *s);\nint leaf_peek(const leaf_t *s);\n"
        "int leaf_step(leaf_t *s, int k, const float in[3]);\n"
        "void leaf_fill(float out[3]);\nfloat leaf_sum(const float *v, int n);\n")
    (src / "app_nav.c").write_text("void f(void) { leaf_reset(&app.nav.est); leaf_fill(app.nav.eta); }\n")
    (src / f"{where}.c").write_text("void m(float *out) {\n  int x = 0;\n  " + call + "\n  (void)x; (void)out;\n}\n")
    objs = _three(tmp_path, b_calls_a=False)
    args = ["--config", _cfg(tmp_path, LAYERS), "--ctx", str(tmp_path / "app_ctx.h"), "--src-dir", str(src)]
    proc = _run(*args, "--header-dir", str(inc), *objs)
    if writes:
        assert proc.returncode == 1, proc.stdout
        assert f"ERROR write: {where} writes app.nav (may write it: app_nav; lines 3)" in proc.stdout
    else:
        assert proc.returncode == 0, proc.stdout
        assert "0 writes outside the owner" in proc.stdout
    # without the header folder the functions are unknown and their calls are not judged
    assert _run(*args, *objs).returncode == 0


def test_the_ownership_table_is_read_from_app_ctx_h() -> None:
    sys.path.insert(0, str(ROOT / "tools"))
    import check_layers

    owners = check_layers.ctx_owners(str(ROOT / "firmware" / "app" / "app_ctx.h"))
    assert owners["sched"] == {"app_sched", "app_thrusters"} and owners["nav"] == {"app_nav"}  # app_thrusters: app_sched.h's thruster half
    assert owners["mis"] == {"app_mission", "app_store"}
    assert set(owners) >= {"sched", "nav", "modes", "mis", "par", "tel", "sign"}


def test_the_core_has_no_pair_left_and_every_known_one_is_in_the_application() -> None:
    with open(CONFIG, "rb") as f:
        cfg = tomllib.load(f)
    core = {p.stem for p in (ROOT / "firmware" / "src").glob("*.c")}
    for kind in ("pairs", "calls_up"):
        for entry in cfg.get("expected", {}).get(kind, []):
            names = entry.replace("<->", " ").replace("->", " ").split()
            assert not core & set(names), f"{entry}: the core's files must not be excepted"
    placed = {o for layer in cfg["layers"] for o in layer["objects"]}
    assert core <= placed, f"core files in no layer of {CONFIG}: {sorted(core - placed)}"
    assert {p.stem for p in (ROOT / "firmware" / "app").glob("*.c")} <= placed


def test_layer_check_passes_on_the_firmware() -> None:
    """make layer-check over the fw-float objects: the controller's files use each other one way only."""
    proc = subprocess.run(["make", "-s", "--no-print-directory", "layer-check"], cwd=ROOT, capture_output=True,
                          text=True, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    for pair in ("controller <-> inner", "controller <-> outer"):
        assert pair not in proc.stdout
    assert "calls up" in proc.stdout and ": ok" in proc.stdout
    # writes through calls of the core and the small state machines are seen, and none is left
    assert "0 writes outside the owner" in proc.stdout


def test_the_operator_thruster_command_goes_through_the_apps_sink() -> None:
    """app_command.c hands MAV_CMD_AUVMPC_THRUSTER_HEALTH to the sink the port registers
    (app.h): its object needs no symbol of the CAN link and its source does not open the
    link's struct (it used to compare the health source with auvmpc_can_link_health and
    cast its context to auvmpc_can_link_t)."""
    proc = subprocess.run(["make", "-s", "--no-print-directory", "layer-check"], cwd=ROOT, capture_output=True,
                          text=True, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    obj = ROOT / "build" / "obj" / "fw-float" / "firmware" / "app" / "app_command.o"
    needs = subprocess.run(["nm", "-u", str(obj)], capture_output=True, text=True, check=True).stdout.split()
    assert needs and not [s for s in needs if s.startswith("auvmpc_can_link")], needs
    src = (ROOT / "firmware" / "app" / "app_command.c").read_text()
    assert "can_link" not in src and "word_fn" in src
