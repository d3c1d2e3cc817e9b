"""Checks made before a run folder is touched: the output folder, the t_pose cache and table files, the Dask
scheduler and the camera. Each failure is one line (InputError, or SpecError for a spec key) and writes nothing.
"""

from __future__ import annotations

import importlib.util
import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np

from dgrasp.errors import InputError, note
from dgrasp.files import writable_parent
from dgrasp.spec import ExperimentSpec, SpecError

# Files a run folder may hold; each must be a file (or absent), or the run would fail at its first write.
RUN_FILES = (
    "trials.jsonl",
    "trials.csv",
    "summary.csv",
    "examples.csv",
    "spec.yaml",
    "run.json",
    "pybullet.log",
    "run.lock",
    "tpose.csv",
    "tpose.json",
    "trace.csv",
)
SCHEDULER_TIMEOUT_S = 5.0  # for the TCP connection to a --scheduler (s)
SCHEDULER_HANDSHAKE_S = 3.0  # for its Dask handshake and identity reply, once connected (s)
PROBE_IMPORT_S = 60.0  # what the probe process may spend starting and importing distributed (s; ~1 s warm)
DASK_PORT = 8786


def out_path(text: str | None, option: str = "--out") -> Path | None:
    """The path of an --out option; an empty one is an error (it would mean the current folder)."""
    if text is None:
        return None
    if not text.strip():
        raise InputError(f"{option} {text!r}: an empty path; name a folder (use . for the current one)")
    return Path(text)


def check_out_dir(path: Path, command: str | None = None, force: bool = False, option: str = "--out") -> None:
    """The run folder can be created (or is a folder) and written, none of its files is a folder, and it is not
    another command's run folder (its spec.yaml and run.json would be overwritten) unless `force`."""
    if path.exists() and not path.is_dir():
        raise InputError(f"{option} {path}: exists and is not a directory")
    writable_parent(path, option)
    for name in RUN_FILES:
        f = path / name
        if f.exists() and not f.is_file():
            raise InputError(f"{option} {path}: {f} exists and is not a file")
    other = _run_command(path)
    if command is not None and other not in (None, command) and not force:
        hint = "; --force to reuse it" if command == "evaluate" else ""
        raise InputError(f"{option} {path}: holds a `{other}` run; choose another folder{hint}")


def _run_command(path: Path) -> str | None:
    """The command of the run recorded in DIR/run.json, or None."""
    try:
        info = json.loads((path / "run.json").read_text())
    except (OSError, ValueError):
        return None
    return info.get("command") if isinstance(info, dict) else None


def use_cache(cli_value: Path | None) -> Path:
    """The t_pose cache folder: --cache (exported as DGRASP_CACHE for the workers), $DGRASP_CACHE, or
    ~/.cache/dgrasp. Raises InputError when it exists and is not a folder."""
    from dgrasp.tpose.cache import cache_dir

    if cli_value is not None:
        os.environ["DGRASP_CACHE"] = str(Path(cli_value).expanduser().absolute())
    root = cache_dir()
    source = "--cache" if cli_value is not None else ("DGRASP_CACHE" if os.environ.get("DGRASP_CACHE") else "cache")
    for path in (root, root / "tpose"):
        if path.exists() and not path.is_dir():
            raise InputError(f"{source} {root}: {path} is a file, not a folder")
    return root


def check_scheduler(
    backend: str, scheduler: str | None, timeout: float = SCHEDULER_TIMEOUT_S, handshake: float = SCHEDULER_HANDSHAKE_S
) -> None:
    """--backend dask needs the dask extra; a --scheduler must answer on its TCP port within `timeout` s and then
    be a Dask scheduler: Dask's handshake and an `identity` reply of type Scheduler within `handshake` s. The
    handshake runs in a child process (dgrasp.runs.scheduler_probe) with capped memory, so a peer that speaks
    another protocol, or none, costs at most `handshake` s and no memory here."""
    if backend != "dask":
        if scheduler:
            raise InputError(f"--scheduler {scheduler}: only with --backend dask")
        return
    if importlib.util.find_spec("distributed") is None:
        raise InputError('--backend dask: needs the dask extra: pip install -e ".[dask]"')
    if not scheduler:
        return
    scheme, _, rest = scheduler.rpartition("://")
    if scheme not in ("", "tcp", "tls"):
        return  # another protocol (ucx, inproc): Dask checks it
    host, _, port = rest.rpartition(":")
    if not host or not port.isdigit():
        host, port = rest, str(DASK_PORT)
    host = host.strip("[]")
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except (OSError, ValueError) as exc:
        why = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
        raise InputError(f"--scheduler {scheduler}: no Dask scheduler answers at {host}:{port} ({why})") from None
    reply = _probe_scheduler(scheduler, handshake)
    if "error" in reply:
        why = reply["error"]
        raise InputError(
            f"--scheduler {scheduler}: {host}:{port} accepts connections but is not a Dask scheduler ({why})"
        )
    if reply.get("type") != "Scheduler":
        what = f"a Dask {reply['type']}" if reply.get("type") else "not a Dask scheduler"
        raise InputError(f"--scheduler {scheduler}: {host}:{port} is {what}; give the scheduler's address")
    if reply.get("n_workers") == 0:
        note(f"--scheduler {scheduler}: the scheduler has no workers yet; trials wait until one joins")


def _probe_scheduler(address: str, handshake: float) -> dict:
    """The child probe's answer for `address` ({"type", "n_workers"} or {"error"}); it is killed after the import
    allowance plus `handshake` s."""
    import dgrasp

    root = str(Path(dgrasp.__file__).resolve().parent.parent)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p))
    command = [sys.executable, "-m", "dgrasp.runs.scheduler_probe", address, repr(float(handshake))]
    try:
        done = subprocess.run(
            command,
            capture_output=True,
            text=True,
            timeout=PROBE_IMPORT_S + handshake,
            env=env,
            stdin=subprocess.DEVNULL,
        )
    except subprocess.TimeoutExpired:
        return {"error": f"no Dask handshake within {PROBE_IMPORT_S + handshake:g} s"}
    lines = done.stdout.strip().splitlines()
    try:
        reply = json.loads(lines[-1]) if lines else None
    except ValueError:
        reply = None
    if not isinstance(reply, dict):
        last = (done.stderr.strip().splitlines() or [f"exit status {done.returncode}"])[-1]
        return {"error": f"the probe failed: {last[:200]}"}
    return reply


def check_controller(spec: ExperimentSpec, source: str) -> None:
    """controller.type must give a Controller subclass (an import path was only imported by the spec's check)."""
    from dgrasp.controllers import controller_class

    try:
        controller_class(spec.controller.type)
    except ValueError as exc:
        key, _, why = str(exc).partition(": ")
        raise SpecError(source, key, why) from None


def check_camera(spec: ExperimentSpec, source: str) -> None:
    """A camera observer must look somewhere: eye ≠ target and not straight along its up axis."""
    if spec.observer.type != "camera":
        return
    from dgrasp.sim.camera import camera_pose

    pose = camera_pose(spec.observer)
    d = np.subtract(pose.target, pose.eye)
    if np.linalg.norm(d) < 1e-6:
        raise SpecError(source, "observer.eye", f"equals observer.target {pose.target}: the camera would see nothing")
    if np.linalg.norm(np.cross(d, pose.up)) < 1e-6 * np.linalg.norm(d):
        raise SpecError(
            source, "observer.eye", f"{pose.eye} looks straight along the camera's up axis {pose.up}; move it sideways"
        )
    seen = path_in_view(spec, pose)
    if not seen:
        key = "observer.eye" if spec.observer.eye is not None or spec.observer.target is not None else "observer.camera"
        raise SpecError(
            source,
            key,
            f"the camera at {list(pose.eye)} looking at {list(pose.target)} ({pose.fov:g}° field of view) never has "
            f"the object's path in view within the first {_view_span(spec):g} s: every trial would see nothing",
        )


VIEW_SAMPLES = 400  # points of the path checked against a camera's view (bounded, whatever the spec's times)


def _view_span(spec: ExperimentSpec) -> float:
    """How long the path is checked against the camera's view (s): the planning horizon or the trial's budget."""
    return min(spec.planner.horizon, spec.sim.max_sim_s)


def path_in_view(spec: ExperimentSpec, pose) -> bool:
    """Whether some point of the object's path (its centre, at the carrier's height) within the view span comes into
    the camera's view, with the object's half-size as margin: VIEW_SAMPLES points; a posed belt (path.pose) at its
    ranges' midpoints and at four draws from them."""
    from dgrasp.motion import paths
    from dgrasp.spec.camera_view import in_view
    from dgrasp.spec.path_section import ROBOT_BASE_XY

    ts = np.linspace(0.0, _view_span(spec), VIEW_SAMPLES)
    z = spec.scene.belt_height + spec.object.footprint / 2
    base = ROBOT_BASE_XY[spec.robot]
    for rng in (None, *(np.random.default_rng(i) for i in range(4))):  # a posed belt: its midpoint, then draws
        xy = paths.from_spec(spec.path, rng=rng, base=base).position(ts)
        points = np.column_stack([xy, np.full(len(ts), z)])
        aspect = pose.width / pose.height
        if in_view(
            points, pose.eye, pose.target, pose.up, pose.fov, aspect, pose.near, pose.far, spec.object.footprint / 2
        ).any():
            return True
        if getattr(spec.path, "pose", None) is None:
            return False
    return False


def check_pregrasp(specs, source: str) -> None:
    """Every setting's arm can take its pre-grasp pose (arm.pregrasp at arm.hover): IK in this process, once per
    distinct robot, pose and solver. Raises SpecError naming arm.pregrasp."""
    from dgrasp.sim.reach import pregrasp_problem

    seen = set()
    for spec in specs:
        a = spec.arm
        key = (spec.robot, a.torso_height, a.pregrasp, a.hover, a.ik_tol, spec.planner.ik_solver)
        if key in seen:
            continue
        seen.add(key)
        problem = pregrasp_problem(spec)
        if problem:
            raise SpecError(source, "arm.pregrasp", problem)
