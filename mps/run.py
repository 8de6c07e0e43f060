"""When to write: the time loop, the run folder and its files (SPEC section 6).

Run folder::

    config.toml        full merged configuration (written before the first step)
    provenance.json    git revision, package versions, backend, device, command line
    forces.csv         t,x_tank,Fx,Fy,Fz   [s, m, N]  force of the liquid on the tank, whole tank
    diagnostics.csv    per-row PPE iterations/residual, kinetic energy, max speed, surface count and
                       the wall-pressure integral of the same force (Fx_wp, Fy_wp, Fz_wp)
    probes.csv         t, p_0, p_1, ...  [Pa]  wall pressure probes (when probes are listed)
    summary.json       counts, steps, wall time, particle-steps/s, PPE iterations, status
    snapshots/*.vtu + snapshots.pvd   particles for ParaView
"""
from __future__ import annotations

import json
import math
import os
import platform
import shutil
import signal
import subprocess
import threading
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import checkpoint as ckpt
from . import config as C
from .backends import get_backend
from .backends.base import DivergenceError, HostParticles
from .cases import get_case
from .io.vtk import write_pvd, write_vtu
from .physics.kernels import DUMMY, FLUID, WALL
from .step import advance, initial_velocity, step_params, tank_motion


class RunError(RuntimeError):
    """A run cannot start or had to stop (the message says why)."""


PPE_STALL_STEPS = 10  # consecutive unconverged PPE solves that stop a run
CHECK_EVERY = 10  # steps between the speed and kinetic-energy checks


def power_bound(cfg: C.Config, mass: float) -> float:
    """P_ref = M (g + A omega^2) u_ref [W]: an upper bound on how fast the liquid can gain kinetic energy.

    The liquid gains kinetic energy from gravity (at most M g |mean w| <= M g u_ref) and from the
    wall's work (at most |F| |v_tank| with |F| <= M (g + A omega^2) and |v_tank| <= A omega <= u_ref);
    u_ref = sqrt(2 g h) + A omega (Config.velocity_scale).  A rise of kinetic energy faster than
    mps.energy_jump * P_ref over CHECK_EVERY steps is energy out of nothing: a blow-up.  Measured on
    the 2D and 3D runs of BENCHMARKS.md the largest legitimate rise is under 5 % of this bound."""
    w = 2 * math.pi * cfg.motion.frequency
    return mass * (cfg.fluid.g + cfg.motion.amplitude * w * w) * cfg.velocity_scale


# ----------------------------------------------------------------------------- configuration


def resolve_config(case_or_file: str, overrides: list[dict] = ()) -> C.Config:
    """Case defaults <- TOML file (if a path was given) <- overrides, validated."""
    if case_or_file.endswith(".toml") or os.sep in case_or_file:
        user = C.read_toml(case_or_file)
        name = user.get("case")
        if not isinstance(name, str):
            raise C.ConfigError(f"{case_or_file}: missing top-level key 'case' (one of the registered cases)")
    else:
        user, name = {}, case_or_file
    for o in overrides:
        user = C.merge(user, o)
    name = user.get("case", name)
    case = get_case(name)
    d = C.merge(case.defaults, user)
    d["case"] = name
    return C.from_dict(d)


# ----------------------------------------------------------------------------- particles


def build_particles(cfg: C.Config):
    """Layout of the case -> host arrays; initial pressure hydrostatic (a CG starting guess)."""
    lay = get_case(cfg.case).build(cfg)
    nf, nw = len(lay.fluid), len(lay.wall)
    if nf == 0:
        raise RunError(f"no fluid particle at mps.dx = {cfg.mps.dx:g} m: refine the spacing or raise the fill")
    pos = np.concatenate([lay.fluid, lay.wall])
    ptype = np.concatenate([np.full(nf, FLUID), np.where(lay.layer == 0, WALL, DUMMY)]).astype(np.int8)
    parent = np.concatenate([np.arange(nf), nf + lay.parent])
    normal = np.concatenate([np.zeros((nf, 3)), lay.normal])
    area = np.concatenate([np.zeros(nf), lay.area])
    vel = np.zeros_like(pos)
    v0 = initial_velocity(cfg)
    vel[nf:, 0] = v0
    if lay.velocity is not None:
        vel[:nf] = lay.velocity
    z_top = pos[:nf, 2].max() + 0.5 * cfg.mps.dx
    p = np.where(ptype != DUMMY, cfg.fluid.rho * cfg.fluid.g * np.maximum(z_top - pos[:, 2], 0.0), 0.0)
    host = HostParticles(pos=pos, vel=vel, p=p, n=np.zeros(len(pos)), ptype=ptype,
                         surf=np.zeros(len(pos), np.int8), ref=pos.copy(), parent=parent.astype(np.int64),
                         normal=normal, area=area)
    return host, lay


def particle_counts(host: HostParticles) -> dict:
    t = host.ptype
    return {"fluid": int(np.sum(t == FLUID)), "wall": int(np.sum(t == WALL)), "dummy": int(np.sum(t == DUMMY)),
            "total": int(t.size)}


# ----------------------------------------------------------------------------- run folder


def prepare_run_dir(out: str | Path, force: bool) -> Path:
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        if not force:
            raise RunError(f"run folder {str(out)!r} exists and is not empty; use --force to overwrite it or choose another --out")
        if out.is_dir():
            shutil.rmtree(out)
        else:
            out.unlink()
    out.mkdir(parents=True, exist_ok=True)
    return out


def provenance(backend_info: dict, argv: list[str] | None) -> dict:
    def git(*a):
        try:
            return subprocess.run(["git", *a], capture_output=True, text=True, timeout=5,
                                  cwd=Path(__file__).resolve().parent).stdout.strip()
        except Exception:
            return ""

    import numba

    import scipy

    return {
        "git_revision": git("rev-parse", "HEAD"),
        "git_dirty": bool(git("status", "--porcelain", "--untracked-files=no")),
        "command_line": argv if argv is not None else sys.argv,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "numba": numba.__version__,
        "scipy": scipy.__version__,
        "host": platform.node(),
        "machine": f"{platform.machine()} {platform.processor()}".strip(),
        "cpu_count": os.cpu_count(),
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        **backend_info,
    }


class _StopRequest:
    """SIGINT/SIGTERM while the loop runs: the first one asks the loop to stop after the current step
    (checkpoint, flushed files, status 'interrupted'); a second one interrupts at once.  Main thread only."""

    def __init__(self):
        self.signal = None
        self._old = {}

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._old[sig] = signal.signal(sig, self._handler)
        return self

    def _handler(self, signum, frame):
        name = signal.Signals(signum).name
        if self.signal is not None:
            raise KeyboardInterrupt(f"interrupted again ({name})")
        self.signal = name

    def __exit__(self, *exc):
        for sig, old in self._old.items():
            signal.signal(sig, old)
        return False


def _truncate_rows(path: Path, header: str, rows: int):
    """Open a CSV of the run for appending after its first ``rows`` data rows (anything later, such as
    rows written after the checkpoint or a partial last line, is cut off)."""
    if not path.exists():
        raise RunError(f"cannot resume: {path} is missing")
    with open(path, "rb") as fh:
        lines = fh.read().split(b"\n")
    complete = lines[:-1]  # after the last newline: empty, or a partial line
    if not complete or complete[0].decode() + "\n" != header:
        raise RunError(f"cannot resume: {path} does not start with the expected header")
    if len(complete) - 1 < rows:
        raise RunError(f"cannot resume: {path} has {len(complete) - 1} complete rows, the checkpoint needs {rows}")
    keep = b"\n".join(complete[:rows + 1]) + b"\n"
    with open(path, "r+b") as fh:
        fh.truncate(len(keep))
    return open(path, "a", buffering=1 << 16)


def _write_json(path: Path, obj: dict):
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(obj, indent=2, default=float) + "\n")
    os.replace(tmp, path)


# ----------------------------------------------------------------------------- simulation


@dataclass
class RunResult:
    run_dir: Path | None
    summary: dict
    times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    forces: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))


class Simulation:
    """A configured run: particles on a backend, the time loop and its outputs."""

    def __init__(self, cfg: C.Config, backend: str = "cpu"):
        self.cfg = cfg
        self.backend = get_backend(backend, cfg.mps.dtype)
        self.prm, self.lattice = step_params(cfg)
        self.host0, self.layout = build_particles(cfg)
        self.counts = particle_counts(self.host0)
        self.scale = cfg.tank.length if cfg.dim == 2 else 1.0  # 2D: per metre -> whole tank
        self.state = self.backend.create(self.host0, self.prm)
        self.t = 0.0
        self.step_no = 0
        self._probes = self._probe_stencils()

    # -- probes: kernel-weighted average of wall-particle pressures near each point -------
    def _probe_stencils(self):
        pts = np.asarray(self.cfg.output.probes, dtype=float).reshape(-1, 3)
        if pts.size == 0:
            return []
        wall = np.flatnonzero(self.host0.ptype == WALL)
        ref = self.host0.ref[wall]
        if self.cfg.dim == 2:
            pts = pts.copy()
            pts[:, 1] = 0.0
        out = []
        h = 2.0 * self.cfg.mps.dx
        for p in pts:
            d = np.linalg.norm(ref - p, axis=1)
            sel = d < h
            if not sel.any():
                sel = d <= d.min() + 1e-12
            w = np.maximum(h - d[sel], 1e-12)
            out.append((wall[sel], w / w.sum()))
        return out

    def probe_pressures(self, host: HostParticles) -> list[float]:
        return [float(np.dot(host.p[i], w)) for i, w in self._probes]

    # -- checkpoints ---------------------------------------------------------------------
    def config_hash(self) -> str:
        return ckpt.config_hash(C.to_toml(self.cfg.to_dict()))

    def restore(self, ck: "ckpt.Checkpoint") -> None:
        """Continue from a checkpoint: particle state, time and step.  On the CPU the neighbour list is
        rebuilt from the positions it was built from before the checkpoint, so that it has the same
        pairs and is rebuilt again at the same steps as in the uninterrupted run (bit-identical
        forces).  The CUDA backend reorders particles at each rebuild; there the list is rebuilt from
        the checkpoint positions (still within skin / 2 of every pair, so correct, but not bit-identical)."""
        self.state = self.backend.restore(ck.host, self.prm, ck.pos_at_list, int(ck.header["neighbour_builds"]),
                                          self.state.box)
        self.t = ck.t
        self.step_no = ck.step

    def write_checkpoint(self, run_dir: Path, iters, sched: dict) -> Path:
        host = self.backend.snapshot(self.state)
        header = {"step": self.step_no, "t": self.t, "config_hash": self.config_hash(), "case": self.cfg.case,
                  "backend": self.backend.name, "neighbour_builds": int(self.state.n_builds), **sched}
        return ckpt.save(run_dir, host, self.backend.list_positions(self.state), iters, header)

    # -- the loop ------------------------------------------------------------------------
    def run(self, run_dir: Path | None = None, argv=None, t_end: float | None = None, progress=None,
            resume: "ckpt.Checkpoint | None" = None) -> RunResult:
        """The time loop.  With ``resume`` (after :meth:`restore`) the run folder's CSV files are cut
        back to the checkpoint's step and appended to; the config and provenance stay."""
        cfg = self.cfg
        t_end = cfg.time.t_end if t_end is None else t_end
        dt = self.prm.dt
        n_steps = int(math.floor(t_end / dt + 1e-9))
        show = cfg.output.progress if progress is None else progress
        times, forces = [], []
        summary = {
            "solver": "mps", "case": cfg.case, "dim": cfg.dim, "backend": self.backend.name,
            "dtype": str(self.backend.dtype), "particles": self.counts, "l0_m": cfg.mps.dx, "dt_s": dt,
            "t_end_s": t_end, "force_scaling": (f"2D: per-metre force x tank.length = {cfg.tank.length:g} m"
                                                if cfg.dim == 2 else "3D: whole tank"),
            "liquid_mass_kg": self.counts["fluid"] * cfg.fluid.rho * self.prm.volume * self.scale,
            "lattice": {"n0": self.lattice.n0, "n0_laplacian": self.lattice.n0_lap, "lambda_m2": self.lattice.lam,
                        "fmag0": self.lattice.fmag0, "re_number_m": self.lattice.re_n, "re_laplacian_m": self.lattice.re_lap},
            "initial_packing": self.layout.relax_stats,
            "status": "running",
        }
        ck_every = cfg.output.checkpoint_interval
        if resume is None:
            iters = []
            snaps = []
            next_out = cfg.time.output_interval
            next_ck = ck_every
        else:
            iters = [int(i) for i in resume.ppe_iters]
            snaps = [tuple(x) for x in resume.header["snapshots"]]
            next_out = float(resume.header["next_output"])
            next_ck = float(resume.header["next_checkpoint"])
            summary["resumed_from"] = {"checkpoint": resume.path.name, "step": resume.step, "t_s": resume.t}
        files = {}
        if run_dir is not None:
            run_dir = Path(run_dir)
            heads = {"forces": "t,x_tank,Fx,Fy,Fz\n",
                     "diag": "t,step,ppe_iters,ppe_residual,kinetic_energy,max_speed,n_surface,Fx_wp,Fy_wp,Fz_wp,neighbour_builds\n"}
            if self._probes:
                heads["probes"] = "t," + ",".join(f"p_{k}" for k in range(len(self._probes))) + "\n"
            names = {"forces": "forces.csv", "diag": "diagnostics.csv", "probes": "probes.csv"}
            if resume is None:
                (run_dir / "config.toml").write_text(C.to_toml(cfg.to_dict()))
                _write_json(run_dir / "provenance.json", provenance(self.backend.describe(), argv))
                for k, head in heads.items():
                    files[k] = open(run_dir / names[k], "w", buffering=1 << 16)
                    files[k].write(head)
            else:
                prov_path = run_dir / "provenance.json"
                prov = json.loads(prov_path.read_text()) if prov_path.exists() else {}
                prov.setdefault("resumes", []).append(
                    {"command_line": argv if argv is not None else sys.argv, "checkpoint": resume.path.name,
                     "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"), **self.backend.describe()})
                _write_json(prov_path, prov)
                rows = self.step_no // cfg.output.force_every
                for k, head in heads.items():
                    files[k] = _truncate_rows(run_dir / names[k], head, rows)
            _write_json(run_dir / "summary.json", summary)
            if cfg.output.vtu and cfg.time.output_interval > 0:
                (run_dir / "snapshots").mkdir(exist_ok=True)
                if resume is None:
                    self._snapshot(run_dir, snaps)
        bar = None
        if show:
            try:
                from tqdm import tqdm

                # on a terminal the bar redraws often; into a log file (make, compare) a line every 30 s
                tty = sys.stderr.isatty()
                bar = tqdm(total=n_steps, initial=self.step_no, unit="step", dynamic_ncols=True, file=sys.stderr,
                           mininterval=0.2 if tty else 30.0, ascii=not tty,
                           bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt} steps [{elapsed}<{remaining}, {rate_fmt}] {postfix}")
            except ImportError:
                bar = None
        speed_limit = 10.0 * cfg.velocity_scale
        p_ref = power_bound(cfg, summary["liquid_mass_kg"])
        ke_last = None  # (t, kinetic energy) at the previous check
        stalled = 0  # consecutive steps whose PPE ended at its iteration limit above its tolerance
        wall0 = time.perf_counter()
        step0 = self.step_no
        status, message = "completed", ""

        def sched():
            return {"snapshots": snaps, "next_output": next_out, "next_checkpoint": next_ck}

        def checkpoint():
            for fh in files.values():
                fh.flush()
            self.write_checkpoint(run_dir, iters, sched())

        with _StopRequest() as stop:
            try:
                while self.step_no < n_steps:
                    info = advance(self.backend, self.state, cfg, self.t)
                    self.t = info.t
                    self.step_no += 1
                    iters.append(info.ppe_iters)
                    f = info.force * self.scale
                    if not np.all(np.isfinite(f)):
                        raise RunError(f"non-finite force at step {self.step_no}, t = {self.t:.6g} s: the run diverged")
                    if info.ppe_iters >= self.prm.ppe_maxiter and not info.ppe_residual <= self.prm.ppe_rtol:
                        stalled += 1
                        if stalled >= PPE_STALL_STEPS:
                            raise RunError(
                                f"PPE not converged in {self.prm.ppe_maxiter} iterations (residual {info.ppe_residual:.3g} > "
                                f"mps.ppe_rtol = {self.prm.ppe_rtol:g}) for {stalled} consecutive steps, at step "
                                f"{self.step_no}, t = {self.t:.6g} s: the run diverged or mps.ppe_maxiter is too small")
                    else:
                        stalled = 0
                    if self.step_no % CHECK_EVERY == 0:
                        vmax = self.backend.max_fluid_speed(self.state)
                        if not vmax <= speed_limit:
                            raise RunError(f"fluid speed {vmax:.3g} m/s above {speed_limit:.3g} m/s (10 u_ref) at step "
                                           f"{self.step_no}, t = {self.t:.6g} s: the run diverged")
                        if cfg.mps.energy_jump > 0:
                            ke_now = self.backend.kinetic_energy(self.state) * self.scale
                            if ke_last is not None:
                                rise, span = ke_now - ke_last[1], self.t - ke_last[0]
                                if not rise <= cfg.mps.energy_jump * p_ref * span:
                                    raise RunError(
                                        f"kinetic energy jumped from {ke_last[1]:.4g} J to {ke_now:.4g} J in {span:.3g} s "
                                        f"(rise {rise / span:.4g} W > mps.energy_jump * P_ref = "
                                        f"{cfg.mps.energy_jump * p_ref:.4g} W) at step {self.step_no}, t = {self.t:.6g} s: "
                                        f"the run diverged")
                            ke_last = (self.t, ke_now)
                    if self.step_no % cfg.output.force_every == 0:
                        times.append(self.t)
                        forces.append(f)
                        if files:
                            files["forces"].write(f"{self.t:.9g},{info.x_tank:.9g},{f[0]:.9g},{f[1]:.9g},{f[2]:.9g}\n")
                            fw = info.force_wall_pressure * self.scale
                            st = self.state
                            ke = self.backend.kinetic_energy(st) * self.scale
                            files["diag"].write(
                                f"{self.t:.9g},{self.step_no},{info.ppe_iters},{info.ppe_residual:.3e},{ke:.9g},"
                                f"{self.backend.max_fluid_speed(st):.6g},{self.backend.n_surface(st)},"
                                f"{fw[0]:.9g},{fw[1]:.9g},{fw[2]:.9g},{st.n_builds}\n")
                            if self._probes:
                                ps = self.probe_pressures(self.backend.snapshot(st))
                                files["probes"].write(f"{self.t:.9g}," + ",".join(f"{v:.9g}" for v in ps) + "\n")
                    if run_dir is not None and cfg.output.vtu and cfg.time.output_interval > 0 and self.t >= next_out - 0.5 * dt:
                        self._snapshot(run_dir, snaps)
                        next_out += cfg.time.output_interval
                    if run_dir is not None and ck_every > 0 and self.t >= next_ck - 0.5 * dt:
                        next_ck += ck_every
                        checkpoint()
                    if bar is not None:
                        bar.update(1)
                        if self.step_no % 20 == 0:
                            bar.set_postfix_str(f"t={self.t:.3f}/{t_end:g} s, PPE it {info.ppe_iters}, Fx={f[0]:.1f} N", refresh=False)
                    if stop.signal is not None and self.step_no < n_steps:
                        if run_dir is not None:
                            checkpoint()
                        raise KeyboardInterrupt(f"{stop.signal}")
            except KeyboardInterrupt as e:
                status = "interrupted"
                message = f"interrupted ({e or 'SIGINT'}) at step {self.step_no}, t = {self.t:.6g} s"
                if run_dir is not None and stop.signal is not None and str(e) == stop.signal:
                    message += f"; checkpoint written, continue with: mps run --resume {run_dir}"
            except RunError as e:
                status, message = "failed", str(e)
            except DivergenceError as e:
                status, message = "failed", f"{e} at step {self.step_no + 1}, t = {self.t:.6g} s: the run diverged"
            finally:
                if bar is not None:
                    bar.close()
                for fh in files.values():
                    fh.close()
        wall = time.perf_counter() - wall0
        it = np.asarray(iters) if iters else np.zeros(1)
        done = self.step_no - step0
        summary.update({
            "status": status, "message": message, "steps": self.step_no, "t_reached_s": self.t,
            "wall_time_s": wall,
            "particle_steps_per_s": self.counts["total"] * done / wall if wall > 0 else None,
            "ppe_iterations_mean": float(it.mean()), "ppe_iterations_max": int(it.max()),
            "neighbour_list_builds": int(self.state.n_builds),
        })
        if resume is not None:
            summary["wall_time_note"] = f"wall time and speed of the resumed part only ({done} steps)"
        if run_dir is not None:
            _write_json(run_dir / "summary.json", summary)
        res = RunResult(run_dir, summary, np.asarray(times), np.asarray(forces).reshape(-1, 3))
        if status == "interrupted":
            raise KeyboardInterrupt(message)
        if status == "failed":
            raise RunError(message)
        return res

    def _snapshot(self, run_dir: Path, snaps: list):
        h = self.backend.snapshot(self.state)
        name = f"snapshots/particles_{len(snaps):05d}.vtu"
        write_vtu(run_dir / name, h.pos, {
            "velocity": h.vel.astype(np.float64), "pressure": h.p.astype(np.float64),
            "number_density": h.n.astype(np.float64), "type": h.ptype.astype(np.int8),
            "surface": h.surf.astype(np.int8),
        }, field_data={"TimeValue": self.t})
        snaps.append((self.t, name))
        write_pvd(run_dir / "snapshots.pvd", snaps)


def resume_run(run_dir: str | Path, backend="cpu", argv=None, progress=None, warn=None) -> RunResult:
    """Continue the run in ``run_dir`` from its newest valid checkpoint (older ones are tried when the
    newest is corrupt or incompatible; each skipped one is reported through ``warn``)."""
    run_dir = Path(run_dir)
    if not (run_dir / "config.toml").is_file():
        raise RunError(f"--resume {str(run_dir)!r}: no config.toml there (not a run folder)")
    cfg = resolve_config(str(run_dir / "config.toml"))
    sim = Simulation(cfg, backend)
    warn = warn or (lambda m: print(f"mps: warning: {m}", file=sys.stderr))
    try:
        ck = ckpt.latest_valid(run_dir, sim.config_hash(), sim.counts["total"], sim.backend.dtype, warn=warn)
    except ckpt.CheckpointError as e:
        raise RunError(f"cannot resume {run_dir}: {e}") from None
    sim.restore(ck)
    return sim.run(run_dir, argv=argv, progress=progress, resume=ck)


def run_case(cfg: C.Config, out: str | Path | None, backend="cpu", force=False, argv=None, progress=None) -> RunResult:
    """Validate everything, then create the run folder and run (nothing is written on bad input)."""
    sim = Simulation(cfg, backend)
    run_dir = prepare_run_dir(out, force) if out is not None else None
    return sim.run(run_dir, argv=argv, progress=progress)


__all__ = ["Simulation", "RunError", "RunResult", "resolve_config", "run_case", "resume_run", "build_particles", "tank_motion"]
