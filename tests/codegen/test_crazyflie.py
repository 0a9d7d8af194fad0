"""``fxtsym generate --target crazyflie``: the Crazyflie out-of-tree controller app, tested without the
firmware (GPL-3, not a package).

The app is compiled with arm-none-eabi-gcc and the firmware's own flags against fxtsym's minimal
firmware headers (``fxtsym.codegen.crazyflie.stub_headers``) and run on QEMU mps2-an386 (Cortex-M4F)
by ``codegen/drivers/fxt_cf_driver.c``, which plays the firmware (and its PID controller).  Every tick
is compared with a reference computed here, independently of the glue: the conversions with SciPy's
rotations and NumPy (scalar-first quaternion, deg -> rad, G -> m/s^2, the legacy pitch sign, the
velocity setpoint integrated in the world and the body frame, np.unwrap for the yaw, the yaw rate
integrated), and the command from the CasADi step Function (double) of the same scenario fed with
those reference inputs (float C against CasADi double: each field within STEP_FLOAT_RTOL of its norm,
the tolerance of the controller's own float tests).
"""
from __future__ import annotations

import json
import struct
import subprocess
from pathlib import Path

import numpy as np
import pytest
from conftest import require_tool
from scipy.spatial.transform import Rotation
from test_codegen_common import ROOT, STEP_FLOAT_RTOL, require_m4f

from fxtsym.cli import main as cli_main
from fxtsym.codegen import build as B
from fxtsym.codegen import crazyflie as CF

SCENARIO = ROOT / "fxtsym" / "scenarios" / "crazyflie21_practical.toml"
RATE = 500
DT = 1.0 / RATE
G = CF.FIRMWARE.gravity                     # m/s^2 per G, the firmware's GRAVITY_MAGNITUDE
MODE_PID, MODE_FXT, MODE_HOLD = 0, 1, 2
DISABLE, ABS, VEL = 0, 1, 2


@pytest.fixture(scope="module")
def app_plan():
    return CF.plan_app()                          # the target's default scenario: the shipped Crazyflie 2.1


@pytest.fixture(scope="module")
def app(app_plan, tmp_path_factory):
    from fxtsym.codegen.output import write_tree
    out = tmp_path_factory.mktemp("cf") / "app"
    write_tree(out, CF.render_app(app_plan))
    man = json.loads((out / "manifest.json").read_text())
    assert man["scenario"]["file"] == "fxtsym/scenarios/crazyflie21_practical.toml"
    return out


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    from fxtsym.codegen import generate
    out = tmp_path_factory.mktemp("cflib") / "generated"
    generate(out, SCENARIO)
    return out


def _require_arm(need_qemu=True):
    require_tool("arm-none-eabi-gcc", "gcc-arm-none-eabi")
    if need_qemu:
        require_tool("qemu-system-arm", "qemu-system-arm")
    require_m4f(need_qemu)                  # newlib (rdimon.specs): libnewlib-arm-none-eabi


# ----------------------------------------------------------------------------- the files

def test_app_files_and_build_files(app, lib):
    files = sorted(p.relative_to(app).as_posix() for p in app.rglob("*") if p.is_file())
    assert files == ["Kbuild", "Makefile", "README.md", "app-config", "manifest.json", "src/Kbuild",
                     "src/fxt.c", "src/fxt.h", "src/fxt_crazyflie.c", "src/fxt_crazyflie.h", "src/fxt_kernels.c",
                     "src/fxt_kernels.h"]
    for name in ("fxt.c", "fxt.h", "fxt_kernels.c", "fxt_kernels.h"):   # the float controller, unchanged
        assert (app / "src" / name).read_bytes() == (lib / "float" / name).read_bytes()
    assert (app / "app-config").read_text() == "CONFIG_CONTROLLER_OOT=y\n"
    assert (app / "Kbuild").read_text() == "obj-y += src/\n"
    assert (app / "src" / "Kbuild").read_text() == "obj-y += fxt.o fxt_crazyflie.o fxt_kernels.o\n"
    mk = (app / "Makefile").read_text()
    assert "include $(CRAZYFLIE_BASE)/tools/make/oot.mk" in mk and "OOT_CONFIG := $(PWD)/app-config" in mk
    man = json.loads((app / "manifest.json").read_text())
    assert man["generator"] == "fxtsym generate" and man["target"]["rate_macro"] == "RATE_500_HZ"
    c = (app / "src" / "fxt_crazyflie.c").read_text()
    assert "#define FXT_CF_RATE_HZ" not in c and "RATE_500_HZ" in (app / "src" / "fxt_crazyflie.h").read_text()


def test_param_and_log_entries_cover_the_manifest(app):
    """One PARAM per element of every parameter, one LOG per element of every command output, with the
    manifest's names and units; every name fits the firmware's TOC (group + name <= 24)."""
    man = json.loads((app / "manifest.json").read_text())
    lay, t = man["layout"], man["target"]
    params = [e for e in t["param"]]
    assert len(params) == sum(f["size"] for f in lay["params"])
    assert [(e["member"], e["element"]) for e in params] == [
        (f"params.{f['name']}", i) for f in lay["params"] for i in range(f["size"])]
    cmd = [e for e in t["log"] if e["group"] == "fxt"]
    assert len(cmd) == sum(f["size"] for f in lay["command"])
    assert [(e["member"], e["element"]) for e in cmd] == [
        (f"command.{f['name']}", i) for f in lay["command"] for i in range(f["size"])]
    c = (app / "src" / "fxt_crazyflie.c").read_text()
    for e in params:
        assert len(e["group"]) + len(e["name"]) <= 24
        assert f"PARAM_ADD(PARAM_FLOAT, {e['name']}, &fxt_cf_the_app.params." in c
    assert any(e["name"] == "thrust" and e["unit"] == "N" for e in cmd)
    assert "/** @brief mass (kg) */" in c
    for e in t["log"]:
        assert len(e["group"]) + len(e["name"]) <= 24
    names = [(e["group"], e["name"]) for e in params + t["log"]]
    assert len(set(names)) == len(names)


def test_hold_ticks_option_sets_the_default_policy(app_plan):
    import dataclasses
    files = CF.render_app(dataclasses.replace(app_plan, hold_ticks=25))
    assert b"#define FXT_CF_HOLD_TICKS 25\n" in files["src/fxt_crazyflie.h"]
    assert json.loads(files["manifest.json"])["target"]["hold_ticks"] == 25
    assert b"#define FXT_CF_HOLD_TICKS 0\n" in CF.render_app(app_plan)["src/fxt_crazyflie.h"]


def test_generation_is_deterministic(app, tmp_path):
    """generate_app (plan, render, write) again, from the scenario's path: the same bytes."""
    again = tmp_path / "again"
    CF.generate_app(again, SCENARIO)
    for p in app.rglob("*"):
        if p.is_file():
            assert (again / p.relative_to(app)).read_bytes() == p.read_bytes(), p


@pytest.mark.parametrize("edit, match", [
    (("control_rate = 500.0", "control_rate = 200.0"), "control rate 200 Hz of the scenario; rule: .*RATE_"),
    (("control_rate = 500.0", "control_rate = 2000.0"), "control rate 2000 Hz .*divides its 1000 Hz loop"),
    (('layout = "x"', 'layout = "+"'), r"layout '\+'.*rule: the firmware's power distribution"),
    (("spin = [1, -1, 1, -1]", "spin = [-1, 1, -1, 1]"), "spin .*rule: the firmware's power distribution"),
])
def test_a_scenario_the_target_cannot_take_is_one_line_exit_2(edit, match, tmp_path, capsys):
    text = SCENARIO.read_text()
    assert edit[0] in text
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace(edit[0], edit[1]))
    import re
    rc = cli_main(["generate", "--target", "crazyflie", "--scenario", str(bad), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and re.search(match, err), err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("argv, match", [
    (["--target", "crazyflie", "--hold-ticks", "70000"], "hold ticks 70000; rule: an integer 0 .. 65535"),
    (["--target", "crazyflie", "--scenario", str(ROOT / "fxtsym/scenarios/paper_section4.toml")],
     r"no \[vehicle.rotors\]; rule"),
    (["--hold-ticks", "3"], "--hold-ticks 3; rule: only with --target crazyflie"),
])
def test_bad_options_are_one_line_exit_2(argv, match, tmp_path, capsys):
    import re
    rc = cli_main(["generate", *argv, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and re.search(match, err), err


def test_a_too_long_name_is_refused():
    with pytest.raises(CF.InputError, match=r"fxt\.a_name_far_too_long_for_it has 29 characters; rule: group \+ name"):
        CF._check_name("fxt", "a_name_far_too_long_for_it")


# ----------------------------------------------------------------------------- the firmware's compiler

@pytest.mark.qemu
def test_app_compiles_with_the_firmware_flags(app, tmp_path):
    _require_arm(need_qemu=False)
    stubs = B.write_crazyflie_stubs(tmp_path / "stubs")
    objs = B.compile_crazyflie_objects(app, stubs, tmp_path / "obj")
    sizes = {}
    for obj in objs:
        out = subprocess.run(["arm-none-eabi-size", "-A", str(obj)], capture_output=True, text=True, check=True).stdout
        sec = {}
        for ln in out.splitlines():
            parts = ln.split()
            if len(parts) >= 2 and parts[1].isdigit():
                sec[parts[0]] = sec.get(parts[0], 0) + int(parts[1])
        sizes[obj.name] = sec
        dis = subprocess.run(["arm-none-eabi-objdump", "-d", str(obj)], capture_output=True, text=True, check=True).stdout
        assert "__aeabi_d" not in dis and ".f64" not in dis, f"double-precision code in {obj.name}"
    glue = sizes["fxt_crazyflie.o"]
    bss = sum(v for k, v in glue.items() if k.startswith(".bss"))
    # the app's one struct: the controller's params, state (with its record of the params), setpoint,
    # measurement, two commands and the glue's own members
    n = {k: sum(f["size"] for f in v) for k, v in json.loads((app / "manifest.json").read_text())["layout"].items()}
    assert 4 * (2 * n["params"] + n["state"] + n["setpoint"] + n["meas"] + 2 * n["command"]) <= bss <= 2048, glue
    text = {n: sum(v for k, v in s.items() if k.startswith(".text")) for n, s in sizes.items()}
    print(f"\n.text per object {text}; .bss of the glue {bss} B")
    # the glue's text is small next to the controller's
    assert text["fxt_crazyflie.o"] < text["fxt.o"] / 4


# ----------------------------------------------------------------------------- one tick on the M4F

def _f32(x):
    return float(np.float32(x))


def _hex(x):
    return struct.pack(">f", np.float32(x)).hex()


def _unhex(h):
    return struct.unpack(">f", bytes.fromhex(h))[0]


def _vehicle(rot: Rotation, p, v, acc_g, gyro_dps):
    """The firmware's state_t / sensorData_t of an attitude: quaternion scalar last, Euler angles in
    degrees with the legacy (inverted) pitch."""
    yaw, pitch, roll = rot.as_euler("ZYX", degrees=True)
    return dict(att=(roll, -pitch, yaw), q=rot.as_quat(), p=p, v=v, acc=acc_g, sacc=(0.0, 0.0, 1.0), gyro=gyro_dps)


def _setpoint(mode, *, pos=(0, 0, 0), vel=(0, 0, 0), acc=(0, 0, 0), yaw=0.0, yaw_rate=0.0, body=False,
              attitude=(0, 0, 0)):
    mode = tuple(mode) + (DISABLE,) * (7 - len(mode))           # x y z roll pitch yaw quat
    return dict(mode=mode, pos=pos, vel=vel, acc=acc, yaw=yaw, yaw_rate=yaw_rate, body=body, att=attitude)


def _tick_record(tick, veh, sp):
    vals = [format(tick, "x")]
    vals += [_hex(x) for x in (*veh["att"], *veh["q"], *veh["p"], *veh["v"], *veh["acc"], *veh["sacc"], *veh["gyro"])]
    vals += [_hex(x) for x in (sp["att"][0], sp["att"][1], sp["yaw"], 0.0, 0.0, sp["yaw_rate"], 0.0, *sp["pos"],
                               *sp["vel"], *sp["acc"])]
    vals += [format(int(sp["body"]), "x")] + [format(m, "x") for m in sp["mode"]]
    return "1 " + " ".join(vals)


def _parse_tick(line):
    parts = line.split()
    out = {"pid_calls": int(parts[0], 16), "control_mode": int(parts[1], 16),
           "control": [_unhex(h) for h in parts[2:6]], "log": {}}
    for tok in parts[6:]:
        name, val = tok.split("=")
        kind, h = val.split(":")
        out["log"][name] = _unhex(h) if kind == "f" else int(h, 16)
    return out


def _log_member(log, group, prefix, size):
    names = CF.element_names(prefix, size)
    return np.array([log[f"{group}.{n}"] for n in names])


class Reference:
    """The glue's mapping, computed independently, and the controller's step (CasADi, double)."""

    def __init__(self, lib: Path):
        import casadi as ca
        self.man = json.loads((lib / "manifest.json").read_text())
        self.lay = self.man["layout"]
        self.step = ca.Function.load(str(lib / "casadi/double/fxt_quav_step_kernel.casadi"))
        self.reset_fn = ca.Function.load(str(lib / "casadi/double/fxt_quav_reset_kernel.casadi"))
        self.params = self.pack("params", self.man["default_params"])

    def pack(self, kind, values):
        return np.concatenate([np.ravel(values[f["name"]]) for f in self.lay[kind]]).astype(float)

    def unpack(self, kind, v):
        out, k = {}, 0
        for f in self.lay[kind]:
            out[f["name"]] = np.array(v[k:k + f["size"]]).ravel()
            k += f["size"]
        return out

    def reset(self):
        self.state = np.array(self.reset_fn(self.params)).ravel()

    def measurement(self, veh):
        rot = Rotation.from_quat(veh["q"])
        return dict(p=np.array(veh["p"]), v=np.array(veh["v"]), q=rot.as_quat(scalar_first=True),
                    omega=np.deg2rad(veh["gyro"]))

    def command(self, sp, meas):
        state, cmd = self.step(self.params, self.state, self.pack("setpoint", sp), self.pack("meas", meas), DT)
        self.state = np.array(state).ravel()
        return self.unpack("command", np.array(cmd).ravel())


def _close(out, ref, what, rtol=STEP_FLOAT_RTOL, atol=1e-6):
    out, ref = np.asarray(out, float), np.asarray(ref, float)
    err = np.max(np.abs(out - ref)) if out.size else 0.0
    scale = max(np.linalg.norm(ref), 1.0)
    assert err <= rtol * scale + atol, f"{what}: {out} vs {ref} (max error {err:.3g})"
    return err


@pytest.fixture(scope="module")
def cf_elf(app, tmp_path_factory):
    _require_arm()
    work = tmp_path_factory.mktemp("cfelf")
    stubs = B.write_crazyflie_stubs(work / "stubs")
    return B.compile_crazyflie_qemu(app, stubs, work / "cf.elf")


def _run(elf, lines, work):
    work.mkdir(parents=True, exist_ok=True)
    f = work / "records.txt"
    f.write_text("".join(ln + "\n" for ln in lines))
    out = [ln for ln in B.run_qemu(elf, [str(f)]).splitlines() if ln.strip()]
    assert len(out) == len(lines), out[-3:]
    return out


def _param_order(elf, work) -> list:
    """The PARAM entries as the app's table lists them (the index record 3 takes)."""
    out = _run(elf, ["0", "2"], work)
    return [tok.split("=")[0] for tok in out[1].split()[1:]]


@pytest.mark.qemu
def test_params_read_back_the_scenario_defaults(cf_elf, lib, tmp_path):
    out = _run(cf_elf, ["0", "2"], tmp_path)
    assert out[0] == "test 1"
    man = json.loads((lib / "manifest.json").read_text())
    got = {}
    for tok in out[1].split()[1:]:
        name, val = tok.split("=")
        kind, h = val.split(":")
        got[name] = _unhex(h) if kind == "f" else int(h, 16)
    expect = {f"fxt.{n}": _f32(v) for f in man["layout"]["params"]
              for n, v in zip(CF.element_names(f["name"], f["size"]), man["default_params"][f["name"]])}
    assert {k: v for k, v in got.items() if k.startswith("fxt.")} == expect
    assert got["fxtApp.holdTicks"] == CF.DEFAULT_HOLD_TICKS and got["fxtApp.maxLead"] == CF.MAX_LEAD_M


@pytest.mark.qemu
def test_one_tick_of_each_setpoint_mode_against_the_reference(cf_elf, lib, tmp_path):
    ref = Reference(lib)
    rng = np.random.default_rng(19)
    rot = Rotation.from_euler("ZYX", [123.0, 8.0, -5.0], degrees=True)       # yaw 123 deg, pitch 8, roll -5
    veh = _vehicle(rot, p=(0.3, -0.2, 0.45), v=(0.1, 0.05, -0.02), acc_g=(0.02, -0.01, 0.05),
                   gyro_dps=tuple(rng.uniform(-30, 30, 3)))
    yaw0 = np.deg2rad(veh["att"][2])
    idle = _setpoint((DISABLE,) * 6 + (DISABLE,))
    manual = _setpoint((DISABLE, DISABLE, ABS, ABS, ABS, VEL), attitude=(3.0, -2.0, 0.0))
    cases = []              # (label, [(tick, setpoint)], expected setpoints per executed tick)
    # absolute position with velocity and acceleration feed-forward; yaw angle across +-180 (unwrapped)
    sp_abs = _setpoint((ABS, ABS, ABS, 0, 0, ABS), pos=(0.5, 0.1, 0.6), vel=(0.2, -0.1, 0.0), acc=(0.3, 0.0, -0.2),
                       yaw=-170.0, yaw_rate=12.0)
    psi = np.unwrap([yaw0, np.deg2rad(-170.0)])[1]
    cases.append(("absolute", [(0, sp_abs)], [dict(p_d=sp_abs["pos"], v_d=sp_abs["vel"], a_d=sp_abs["acc"],
                                                   psi_d=psi, psi_d_dot=np.deg2rad(12.0))]))
    # velocity, world frame, yaw rate: the position integrated from the vehicle's, the yaw from its yaw
    v = np.array([0.4, -0.3, 0.2])
    sp_vw = _setpoint((VEL, VEL, VEL, 0, 0, VEL), vel=tuple(v), yaw_rate=-40.0)
    p0 = np.array(veh["p"])
    cases.append(("velocity world", [(0, sp_vw), (1, sp_vw), (2, sp_vw)], [
        dict(p_d=p0 + v * DT, v_d=v, a_d=(0, 0, 0), psi_d=yaw0 + np.deg2rad(-40.0) * DT, psi_d_dot=np.deg2rad(-40.0)),
        dict(p_d=p0 + 2 * v * DT, v_d=v, a_d=(0, 0, 0), psi_d=yaw0 + 2 * np.deg2rad(-40.0) * DT,
             psi_d_dot=np.deg2rad(-40.0))]))
    # velocity, body frame (rotated by the vehicle's yaw), z absolute; yaw held
    vb = np.array([0.5, 0.2, 0.0])
    vw = Rotation.from_euler("z", yaw0).apply(vb)
    sp_vb = _setpoint((VEL, VEL, ABS, 0, 0, DISABLE), pos=(9.0, 9.0, 0.7), vel=tuple(vb), body=True)
    cases.append(("velocity body", [(0, sp_vb)], [dict(p_d=(p0[0] + vw[0] * DT, p0[1] + vw[1] * DT, 0.7),
                                                       v_d=(vw[0], vw[1], 0.0), a_d=(0, 0, 0), psi_d=yaw0,
                                                       psi_d_dot=0.0)]))
    # a velocity far too large: the integrated position stays within maxLead (1 m) of the vehicle
    sp_fast = _setpoint((VEL, VEL, VEL, 0, 0, VEL), vel=(1e6, -1e6, 0.0), yaw_rate=0.0)
    cases.append(("velocity lead", [(0, sp_fast)], [dict(p_d=(p0[0] + 1.0, p0[1] - 1.0, p0[2]), v_d=(1e6, -1e6, 0),
                                                         a_d=(0, 0, 0), psi_d=yaw0, psi_d_dot=0.0)]))
    lines, plan = ["0"], []
    for label, ticks, expected in cases:
        for sp in (idle, manual):        # not in position mode: the PID controller; then a fresh entry
            lines.append(_tick_record(0, veh, sp))
            plan.append((label, "pid", None))
        k = 0
        for tick, sp in ticks:
            lines.append(_tick_record(tick, veh, sp))
            if tick % (1000 // RATE):
                plan.append((label, "skip", None))
            else:
                plan.append((label, "fxt", expected[k]))
                k += 1
    out = _run(cf_elf, lines, tmp_path)[1:]
    meas_ref = ref.measurement(veh)
    worst, prev, pid_calls = {}, None, 0
    for (label, kind, exp), line in zip(plan, out):
        r = _parse_tick(line)
        log = r["log"]
        if kind == "pid":
            pid_calls += 1
            assert r["pid_calls"] == pid_calls and r["control_mode"] == 0 and log["fxtApp.mode"] == MODE_PID, label
            ref.reset()
            continue
        if kind == "skip":       # between control ticks: no step, control_t and the logs keep the last tick's
            assert r["control"] == prev["control"] and log == prev["log"], label
            continue
        assert r["pid_calls"] == pid_calls and log["fxtApp.mode"] == MODE_FXT and log["fxtApp.status"] == 0, label
        assert r["control_mode"] == 1                                  # controlModeForceTorque
        err = {}
        # the conversions
        err["q"] = _close(_log_member(log, "fxtIn", "q", 4), meas_ref["q"], f"{label}: q (w first)", 0, 2e-7)
        err["omega"] = _close(_log_member(log, "fxtIn", "omega", 3), meas_ref["omega"], f"{label}: omega", 0, 1e-6)
        err["p, v"] = max(_close(_log_member(log, "fxtIn", "p", 3), meas_ref["p"], f"{label}: p", 0, 1e-7),
                          _close(_log_member(log, "fxtIn", "v", 3), meas_ref["v"], f"{label}: v", 0, 1e-7))
        err["acc"] = _close(_log_member(log, "fxtIn", "acc", 3), np.array(veh["acc"]) * G, f"{label}: acc", 0, 1e-6)
        yaw, pitch, roll = rot.as_euler("ZYX")
        err["rpy"] = _close(_log_member(log, "fxtIn", "rpy", 3), [roll, pitch, yaw], f"{label}: rpy", 0, 1e-6)
        for name in ("p_d", "v_d", "a_d"):
            err[name] = _close(_log_member(log, "fxtIn", name, 3), exp[name], f"{label}: {name}", 1e-6, 1e-6)
        err["psi_d"] = _close([log["fxtIn.psi_d"]], [exp["psi_d"]], f"{label}: psi_d", 0, 2e-6)
        err["psi_d_dot"] = _close([log["fxtIn.psi_d_dot"]], [exp["psi_d_dot"]], f"{label}: psi_d_dot", 0, 1e-6)
        # the command of one step on the reference inputs
        cmd = ref.command({k: np.ravel(exp[k]) for k in exp}, meas_ref)
        err["control_t"] = _close(r["control"], np.concatenate([cmd["thrust"], cmd["torque"]]), f"{label}: control_t",
                                  atol=1e-9)
        for f in ref.lay["command"]:
            n = f["name"]
            err[f"log {n}"] = _close(_log_member(log, "fxt", n, f["size"]), cmd[n], f"{label}: LOG fxt.{n}", atol=1e-9)
        conv = max(v for k, v in err.items() if not k.startswith(("log", "control_t")))
        cmd_err = max(v for k, v in err.items() if k.startswith(("log", "control_t")))
        w = worst.get(label, (0.0, 0.0))
        worst[label] = (max(w[0], conv), max(w[1], cmd_err))
        prev = r
    print("\nmax abs error per mode (conversions; command and LOG fxt vs CasADi double):",
          {k: f"{a:.2g}; {b:.2g}" for k, (a, b) in worst.items()})
    assert set(worst) == {label for label, _, _ in cases}


@pytest.mark.qemu
def test_error_policy_holds_then_falls_back_until_position_mode_is_entered_again(cf_elf, app, tmp_path):
    """mass := NaN makes the step fail (FXT_ERR_NONFINITE): the last good command is held for holdTicks
    control ticks, then the PID controller flies, also after mass is restored, until re-entry."""
    man = json.loads((app / "manifest.json").read_text())
    order = _param_order(cf_elf, tmp_path / "order")
    assert sorted(order) == sorted(["fxtApp.holdTicks", "fxtApp.maxLead"] +
                                   [f"fxt.{e['name']}" for e in man["target"]["param"]])
    i_hold, i_mass = order.index("fxtApp.holdTicks"), order.index("fxt.mass")
    mass = man["default_params"]["mass"][0]
    veh = _vehicle(Rotation.from_euler("z", 30, degrees=True), p=(0, 0, 0.5), v=(0, 0, 0), acc_g=(0, 0, 0),
                   gyro_dps=(0, 0, 0))
    sp = _setpoint((ABS, ABS, ABS, 0, 0, ABS), pos=(0.1, 0.0, 0.6), yaw=30.0)
    idle = _setpoint((DISABLE,) * 7)
    nan = struct.pack(">f", float("nan")).hex()
    lines = ["0", f"3 {i_hold:x} 2", _tick_record(0, veh, sp), _tick_record(2, veh, sp),
             f"3 {i_mass:x} {nan}",
             _tick_record(4, veh, sp), _tick_record(6, veh, sp), _tick_record(8, veh, sp), _tick_record(9, veh, sp),
             f"3 {i_mass:x} {_hex(mass)}", _tick_record(10, veh, sp),
             _tick_record(12, veh, idle), _tick_record(14, veh, sp)]
    out = _run(cf_elf, lines, tmp_path)
    assert out[1] == "ok" and out[4] == "ok" and out[9] == "ok"
    t = {k: _parse_tick(out[k]) for k in (2, 3, 5, 6, 7, 8, 10, 11, 12)}
    assert [t[k]["log"]["fxtApp.mode"] for k in (2, 3, 5, 6, 7, 8, 10, 11, 12)] == [
        MODE_FXT, MODE_FXT, MODE_HOLD, MODE_HOLD, MODE_PID, MODE_PID, MODE_PID, MODE_PID, MODE_FXT]
    assert t[5]["log"]["fxtApp.status"] == 2                      # FXT_ERR_NONFINITE
    assert t[5]["control"] == t[3]["control"] == t[6]["control"]  # the last good command, held
    assert [t[k]["pid_calls"] for k in (3, 7, 8, 10, 11, 12)] == [0, 1, 2, 3, 4, 4]
    assert t[7]["control_mode"] == 0 and t[12]["control_mode"] == 1
    assert t[7]["log"]["fxtApp.failures"] == 3
    assert t[12]["log"]["fxtApp.failures"] == 0 and t[12]["log"]["fxtApp.status"] == 0


@pytest.mark.qemu
def test_yaw_angle_unwrapped_and_yaw_rate_integrated_stay_bounded(cf_elf, tmp_path):
    """Angle mode: psi_d follows np.unwrap of the setpoints (from the vehicle's yaw) across +-180 deg; a
    huge angle stays finite.  Rate mode at 10,000 deg/s for 200 control ticks: psi_d is the integral
    modulo 2 pi, continuous, and within 16 pi (moved back by whole turns at the bound)."""
    veh = _vehicle(Rotation.from_euler("z", 150, degrees=True), p=(0, 0, 0.5), v=(0, 0, 0), acc_g=(0, 0, 0),
                   gyro_dps=(0, 0, 0))
    yaw0 = np.deg2rad(150.0)
    targets = [170.0, 179.0, -179.0, -170.0, 10.0, -100.0, 100.0, -179.9, 179.9, -90.0]
    idle = _setpoint((DISABLE,) * 7)
    lines = ["0", _tick_record(0, veh, idle)]
    lines += [_tick_record(2 * k, veh, _setpoint((ABS, ABS, ABS, 0, 0, ABS), pos=(0, 0, 0.5), yaw=t))
              for k, t in enumerate(targets)]
    lines += [_tick_record(0, veh, _setpoint((ABS, ABS, ABS, 0, 0, ABS), pos=(0, 0, 0.5), yaw=3e38))]
    n_rate, rate = 200, 10000.0
    lines += [_tick_record(0, veh, idle)]
    lines += [_tick_record(2 * k, veh, _setpoint((ABS, ABS, ABS, 0, 0, VEL), pos=(0, 0, 0.5), yaw_rate=rate))
              for k in range(n_rate)]
    out = _run(cf_elf, lines, tmp_path)[1:]
    angle = [_parse_tick(ln)["log"] for ln in out[1:1 + len(targets)]]
    expect = np.unwrap([yaw0] + list(np.deg2rad(targets)))[1:]
    got = np.array([lg["fxtIn.psi_d"] for lg in angle])
    assert np.max(np.abs(got - expect)) < 2e-6, (got, expect)
    assert all(lg["fxtApp.mode"] == MODE_FXT for lg in angle)
    huge = _parse_tick(out[1 + len(targets)])["log"]
    assert np.isfinite(huge["fxtIn.psi_d"]) and abs(huge["fxtIn.psi_d"]) <= 16 * np.pi + np.pi
    assert huge["fxtApp.status"] == 0 and huge["fxtApp.mode"] == MODE_FXT
    logs = [_parse_tick(ln)["log"] for ln in out[-n_rate:]]
    psi = np.array([lg["fxtIn.psi_d"] for lg in logs])
    step = np.deg2rad(rate) * DT
    ref = yaw0 + step * np.arange(1, n_rate + 1)
    assert np.all(np.abs(psi) <= 16 * np.pi)
    assert np.max(np.abs(np.angle(np.exp(1j * (psi - ref))))) < 2e-3          # the integral, modulo 2 pi
    jumps = np.diff(psi) - step
    moved = np.abs(jumps) > 1e-3
    assert 1 <= moved.sum() <= 2 and np.allclose(jumps[moved] / (2 * np.pi), np.round(jumps[moved] / (2 * np.pi)),
                                                 atol=1e-3)
    assert np.max(np.abs(jumps[~moved])) < 1e-4                               # continuous in between
    assert all(lg["fxtIn.psi_d_dot"] == pytest.approx(np.deg2rad(rate), rel=1e-6) for lg in logs)


@pytest.mark.qemu
def test_default_policy_falls_back_at_once(cf_elf, tmp_path):
    i_mass = _param_order(cf_elf, tmp_path / "order").index("fxt.mass")
    veh = _vehicle(Rotation.identity(), p=(0, 0, 0.5), v=(0, 0, 0), acc_g=(0, 0, 0), gyro_dps=(0, 0, 0))
    sp = _setpoint((ABS, ABS, ABS, 0, 0, ABS), pos=(0, 0, 0.5))
    lines = ["0", _tick_record(0, veh, sp), f"3 {i_mass:x} {_hex(-1.0)}", _tick_record(2, veh, sp)]
    out = _run(cf_elf, lines, tmp_path)
    first, failed = _parse_tick(out[1]), _parse_tick(out[3])
    assert first["log"]["fxtApp.mode"] == MODE_FXT and failed["log"]["fxtApp.mode"] == MODE_PID
    assert failed["log"]["fxtApp.status"] == 7 and failed["pid_calls"] == 1   # FXT_ERR_PARAMS (mass > 0)


@pytest.mark.qemu
@pytest.mark.parametrize("edit, match", [
    (("src/fxt_crazyflie.h", "#define FXT_CF_RATE_HZ RATE_500_HZ", "#define FXT_CF_RATE_HZ RATE_250_HZ"),
     "FXT_CF_RATE_HZ is not the scenario's control rate"),
    (("src/fxt_crazyflie.h", "#define FXT_CF_RATE_HZ RATE_500_HZ", "#define FXT_CF_RATE_HZ 300"),
     "does not divide the firmware's RATE_MAIN_LOOP"),
    (("src/fxt.h", "#define FXT_QUAV_CONTROL_RATE_HZ 5.0e+02F", "#define FXT_QUAV_CONTROL_RATE_HZ 1.0e+03F"),
     "generated for another control rate"),
])
def test_the_rate_is_checked_at_compile_time(app, tmp_path, edit, match):
    """The glue refuses to compile when its rate, the scenario's and the controller's disagree."""
    _require_arm(need_qemu=False)
    import shutil
    work = tmp_path / "app"
    shutil.copytree(app, work)
    path, old, new = edit
    text = (work / path).read_text()
    assert old in text
    (work / path).write_text(text.replace(old, new))
    stubs = B.write_crazyflie_stubs(tmp_path / "stubs")
    with pytest.raises(RuntimeError, match=match):
        B.compile_crazyflie_objects(work, stubs, tmp_path / "obj")


def test_vehicle_file_is_the_scenarios_airframe_and_the_firmwares_motor_order():
    """fxtsym/vehicles/crazyflie21.toml is the shipped scenario's airframe, and fxtsym's allocation of its
    rotors gives each firmware motor the force powerDistributionForceTorque computes: fxtsym rotor i is
    motor 5 - i (the firmware's formula, from power_distribution_quadrotor.c's documented signs, here)."""
    import tomllib
    from fxtsym import scenarios
    from fxtsym.quadrotor.rotors import allocation_numeric, rotor_positions
    veh = tomllib.loads((ROOT / "fxtsym/vehicles/crazyflie21.toml").read_text())
    scn = tomllib.loads(SCENARIO.read_text())
    assert veh["name"] == "crazyflie21" and "crazyflie-firmware" in veh["source"]
    from fxtsym.scenarios.vehicles import load_vehicle_file
    assert load_vehicle_file("crazyflie21").vehicle == scenarios.load(SCENARIO).vehicle
    assert veh["vehicle"]["mass"] == scn["vehicle"]["mass"] == 0.029
    r = scenarios.load(SCENARIO).vehicle.rotors
    rx, ry = rotor_positions(r.layout, r.arm)
    A = allocation_numeric(rx, ry, [s * r.c_tau_f for s in r.spin])
    a = 0.707106781 * r.arm                          # the firmware's arm = 0.707106781 * ARM_LENGTH
    signs = {1: (-1, -1, -1), 2: (-1, 1, 1), 3: (1, 1, -1), 4: (1, -1, 1)}   # roll, pitch, yaw parts of M1..M4
    rng = np.random.default_rng(5)
    for w in rng.normal(size=(20, 4)) * [0.3, 1e-3, 1e-3, 1e-4]:
        f = np.linalg.solve(A, w)                    # fxtsym's rotor thrusts for the wrench (T, tau_x, tau_y, tau_z)
        fw = {m: w[0] / 4 + sr * w[1] / (4 * a) + sp * w[2] / (4 * a) + sy * w[3] / (4 * r.c_tau_f)
              for m, (sr, sp, sy) in signs.items()}
        assert np.allclose(f, [fw[4 - i] for i in range(4)], rtol=1e-8, atol=0)   # 0.707106781: 2e-10 from cos 45


def _extreme(rng, n):
    """n finite float32 values: 0, -0, subnormals, +-FLT_MAX and log-uniform magnitudes up to it."""
    fmax = float(np.finfo(np.float32).max)
    special = [0.0, -0.0, 1e-45, -1e-40, fmax, -fmax, 1e38, -3e37, 1.0, -1.0]
    v = np.sign(rng.standard_normal(n)) * 10.0 ** rng.uniform(-45, 38.5, n)
    v = np.clip(v, -fmax, fmax)
    pick = rng.random(n) < 0.2
    v[pick] = rng.choice(special, pick.sum())
    return [float(np.float32(x)) for x in v]


def _crafted_records():
    """The finite inputs that overflow a naive glue: a body-frame velocity of +-FLT_MAX rotated by 45 deg,
    an acceleration of FLT_MAX G, a velocity of FLT_MAX integrated from FLT_MAX, a yaw rate of FLT_MAX."""
    fmax = float(np.finfo(np.float32).max)
    veh = _vehicle(Rotation.from_euler("z", 45, degrees=True), p=(fmax, -fmax, fmax), v=(fmax, fmax, -fmax),
                   acc_g=(fmax, -fmax, fmax), gyro_dps=(fmax, -fmax, fmax))
    sp = _setpoint((VEL, VEL, VEL, 0, 0, VEL), vel=(fmax, -fmax, fmax), yaw_rate=fmax, body=True)
    sp2 = _setpoint((VEL, VEL, VEL, 0, 0, ABS), vel=(-fmax, fmax, -fmax), yaw=-fmax, body=True,
                    pos=(fmax, fmax, -fmax), acc=(fmax, -fmax, fmax))
    return [_tick_record(2 * k, veh, s) for k, s in enumerate((sp, sp, sp2, sp2))]


def _fuzz_records(seed, n):
    rng = np.random.default_rng(seed)
    lines = ["0"] + _crafted_records()
    for k in range(n - len(lines) + 1):
        vals = _extreme(rng, 38)
        veh = dict(att=vals[0:3], q=vals[3:7], p=vals[7:10], v=vals[10:13], acc=vals[13:16], sacc=vals[16:19],
                   gyro=vals[19:22])
        modes = tuple(int(m) for m in rng.choice([ABS, VEL], 3)) + (0, 0, int(rng.choice([DISABLE, ABS, VEL])))
        sp = dict(mode=modes + (DISABLE,), att=(vals[22], vals[23], 0.0), yaw=vals[24], yaw_rate=vals[25],
                  pos=vals[26:29], vel=vals[29:32], acc=vals[32:35], body=bool(rng.random() < 0.5))
        lines.append(_tick_record(2 * k, veh, sp))
    return lines


def _check_fuzz_output(out, n):
    assert out[0] == "test 1" and len(out) == n + 1
    for line in out[1:]:
        r = _parse_tick(line)
        bad = [k for k, v in r["log"].items() if isinstance(v, float) and not np.isfinite(v)]
        assert not bad and np.all(np.isfinite(r["control"])), (bad, line[:300])
        # every finite input is taken: the step succeeds, fxtsym's command drives the motors
        assert r["log"]["fxtApp.status"] == 0 and r["log"]["fxtApp.mode"] == MODE_FXT, line[:300]
        assert abs(r["log"]["fxtIn.psi_d"]) <= 16 * np.pi


@pytest.mark.qemu
def test_every_finite_input_gives_finite_outputs_on_the_m4f(cf_elf, tmp_path):
    """Hostile but finite firmware inputs (up to +-FLT_MAX, subnormals, zero quaternions) in every position
    mode: every LOG value and control_t stay finite, and the controller takes them (FXT_OK)."""
    n = 300
    _check_fuzz_output(_run(cf_elf, _fuzz_records(23, n), tmp_path), n)


def test_every_finite_input_gives_finite_outputs_with_sanitizers(app, tmp_path):
    """The same on the host, built with AddressSanitizer and UndefinedBehaviorSanitizer."""
    require_tool("gcc", "gcc")
    stubs = B.write_crazyflie_stubs(tmp_path / "stubs")
    exe = B.compile_crazyflie_host(app, stubs, tmp_path / "cf_host")
    n = 1000
    f = tmp_path / "records.txt"
    f.write_text("".join(ln + "\n" for ln in _fuzz_records(29, n)))
    res = subprocess.run([str(exe), str(f)], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]
    _check_fuzz_output([ln for ln in res.stdout.splitlines() if ln.strip()], n)


def test_shipped_scenario_is_fxtsym_designs_for_the_vehicle_file(tmp_path):
    """fxtsym/scenarios/crazyflie21_practical.toml is what `fxtsym design` writes for
    fxtsym/vehicles/crazyflie21.toml (with the command its header names), below its own header."""
    out = tmp_path / "designed.toml"
    rc = cli_main(["design", "--vehicle", "crazyflie21", "--model-error", "mass=0.2", "--name",
                   "crazyflie21_practical", "--out", str(out)])
    assert rc == 0
    shipped = SCENARIO.read_text()
    assert "--vehicle crazyflie21 --model-error mass=0.2 --name crazyflie21_practical" in shipped
    assert shipped[shipped.index("# written by fxtsym design"):] == out.read_text()


def test_rotor_drag_needs_k_f_only_when_nonzero():
    """No rotor drag (k_d = k_z = 0, as fxtsym design writes it) needs no k_f; a drag does."""
    import copy
    import tomllib
    from fxtsym.core.errors import ScenarioError
    from fxtsym.scenarios.vehicles import vehicle_from_dict
    data = tomllib.loads((ROOT / "fxtsym/vehicles/crazyflie21.toml").read_text())
    zero = copy.deepcopy(data)
    zero["vehicle"]["rotors"].update(k_d=0.0, k_z=0.0)
    assert vehicle_from_dict(zero).vehicle.rotors.k_d == 0.0
    for key in ("k_d", "k_z"):
        drag = copy.deepcopy(data)
        drag["vehicle"]["rotors"].update({"k_d": 0.0, "k_z": 0.0, key: 1e-7})
        with pytest.raises(ScenarioError, match=rf"vehicle.rotors.{key}.*needs k_f"):
            vehicle_from_dict(drag)


def test_the_app_needs_an_output_folder(capsys):
    rc = cli_main(["generate", "--target", "crazyflie"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and err == ("fxtsym generate: error: --target crazyflie needs --out DIR; rule: the repository's "
                               "generated/ holds the library")


@pytest.mark.qemu
def test_a_transient_nan_is_held_over_and_does_not_poison_the_integrators(cf_elf, tmp_path):
    """holdTicks = 3: a tick whose velocity x and yaw rate are NaN is refused by the step (FXT_ERR_NONFINITE)
    and the last good command is held; on the next tick fxtsym flies again, the x integrator restarted at the
    vehicle, y and z and the yaw integrated on as if the NaN tick had not been."""
    i_hold = _param_order(cf_elf, tmp_path / "order").index("fxtApp.holdTicks")
    yaw0 = 20.0
    veh = _vehicle(Rotation.from_euler("z", yaw0, degrees=True), p=(0.1, 0.2, 0.5), v=(0, 0, 0), acc_g=(0, 0, 0),
                   gyro_dps=(0, 0, 0))
    v, rate = np.array([0.3, -0.2, 0.1]), 30.0
    good = _setpoint((VEL, VEL, VEL, 0, 0, VEL), vel=tuple(v), yaw_rate=rate)
    bad = _setpoint((VEL, VEL, VEL, 0, 0, VEL), vel=(float("nan"), v[1], v[2]), yaw_rate=float("nan"))
    idle = _setpoint((DISABLE,) * 7)
    lines = ["0", f"3 {i_hold:x} 3", _tick_record(0, veh, idle), _tick_record(0, veh, good),
             _tick_record(2, veh, bad), _tick_record(4, veh, good)]
    out = _run(cf_elf, lines, tmp_path)
    t0, tb, t1 = (_parse_tick(out[k]) for k in (3, 4, 5))
    assert [t["log"]["fxtApp.mode"] for t in (t0, tb, t1)] == [MODE_FXT, MODE_HOLD, MODE_FXT]
    assert tb["log"]["fxtApp.status"] == 2 and tb["control"] == t0["control"]
    p0 = np.array(veh["p"])
    expect = np.array([p0[0] + v[0] * DT, p0[1] + 3 * v[1] * DT, p0[2] + 3 * v[2] * DT])
    assert np.allclose(_log_member(t1["log"], "fxtIn", "p_d", 3), expect, rtol=0, atol=1e-6)
    assert t1["log"]["fxtIn.psi_d"] == pytest.approx(np.deg2rad(yaw0) + 2 * np.deg2rad(rate) * DT, abs=1e-6)
    assert t1["log"]["fxtApp.failures"] == 1
