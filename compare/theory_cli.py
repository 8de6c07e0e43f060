"""`python -m compare theory`: linear sloshing theory of the tank, as a table or as JSON.

    python -m compare theory --radius 0.235 --length 0.94 --fill 0.5 --amplitude 0.015 \\
        --freq 1.0 1.1 1.2 1.3 1.4 --json [--convergence] [--damping 0.02] [--modes 6]
    python -m compare theory --config data/case_paper.toml --freq 1.2
    python -m compare theory --shape box --width 1.0 --height 0.5 --fill 0.6 --length 1 --freq 0.8
"""
from __future__ import annotations

import argparse
import json
import math
import sys

import numpy as np

from sloshcase.config import Fluid, Motion, Tank

from . import theory as th
from .config import load_toml, ConfigError

PUBLISHED_HALF_FULL_LAMBDA_1 = 1.3557   # McIver 1989 JFM 201; Faltinsen & Timokha 2009


def fkey(f: float) -> str:
    """JSON key of a frequency: '1.0', '1.25' (shortest exact-looking decimal)."""
    s = f"{f:.10g}"
    return s if ("." in s or "e" in s) else s + ".0"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", help="case TOML or run folder config.toml ([tank], [motion], [fluid])")
    p.add_argument("--shape", choices=["cylinder", "box"], help="tank cross-section (default cylinder)")
    p.add_argument("--radius", type=float, help="cylinder radius R [m]")
    p.add_argument("--width", type=float, help="box width along x [m]")
    p.add_argument("--height", type=float, help="box height [m] (depth = fill x height)")
    p.add_argument("--length", type=float, help="tank length along the axis [m] (force = L x per metre)")
    p.add_argument("--fill", type=float, help="depth / diameter (cylinder) or depth / height (box)")
    p.add_argument("--amplitude", type=float, help="sway amplitude A [m]")
    p.add_argument("--freq", type=float, nargs="*", default=None, help="excitation frequencies f [Hz]")
    p.add_argument("--rho", type=float, help="liquid density [kg/m^3]")
    p.add_argument("--g", type=float, help="gravity [m/s^2]")
    p.add_argument("--modes", type=int, default=6, help="number of sway modes (>= 4 reported)")
    p.add_argument("--damping", type=float, default=0.0,
                   help="modal damping ratio zeta for a damped amplitude (undamped always reported)")
    p.add_argument("--levels", type=int, default=th.Discretisation.levels,
                   help="FE uniform refinements (levels + 1 meshes; Richardson on the last three)")
    p.add_argument("--h0", type=float, default=th.Discretisation.h0_over_size,
                   help="coarsest element size / R (cylinder) or / (W/2) (box)")
    p.add_argument("--method", choices=["auto", "fe", "closed-form"], default="auto",
                   help="box only: closed form (default) or the FE method")
    p.add_argument("--convergence", action="store_true", help="show every FE level and the orders")
    p.add_argument("--json", action="store_true", help="print JSON")


def resolve_case(args) -> dict:
    """Merge --config with explicit flags into one validated case dictionary (SI units)."""
    tank, fluid = Tank(), Fluid()  # the shared defaults (the paper's case), one definition (sloshcase)
    case = {"shape": tank.shape, "radius": tank.radius, "length": tank.length, "width": tank.width,
            "height": tank.height, "fill": tank.fill, "amplitude": Motion().amplitude,
            "frequency": [1.0, 1.1, 1.2, 1.3, 1.4], "rho": fluid.rho, "g": fluid.g}
    if args.config:
        cfg = load_toml(args.config)
        tank, motion, fluid = cfg.get("tank", {}), cfg.get("motion", {}), cfg.get("fluid", {})
        if motion.get("kind") == "table" and (args.amplitude is None or not args.freq):
            raise ConfigError(f"{args.config}: motion.kind = 'table': the steady force amplitudes are for a sine; "
                              "give --amplitude and --freq, or use compare.theory.motion_force_history for the table")
        for k in ("shape", "radius", "length", "width", "height", "fill"):
            if k in tank:
                case[k] = tank[k]
        if "amplitude" in motion:
            case["amplitude"] = motion["amplitude"]
        if "frequency" in motion:
            case["frequency"] = [motion["frequency"]]
        for k in ("rho", "g"):
            if k in fluid:
                case[k] = fluid[k]
    for k in ("shape", "radius", "length", "width", "height", "fill", "amplitude", "rho", "g"):
        v = getattr(args, k)
        if v is not None:
            case[k] = v
    if args.freq is not None:
        case["frequency"] = list(args.freq)
    for k in ("radius", "length", "width", "height", "amplitude", "rho", "g"):
        if not (isinstance(case[k], (int, float)) and case[k] > 0):
            raise ConfigError(f"{k} must be a positive number, got {case[k]!r}")
    if not 0.0 < case["fill"] < 1.0:
        raise ConfigError(f"fill must be in (0, 1), got {case['fill']!r}")
    if any(f <= 0 for f in case["frequency"]):
        raise ConfigError(f"frequencies must be > 0 Hz, got {case['frequency']!r}")
    if case["shape"] not in ("cylinder", "box"):
        raise ConfigError(f"tank.shape must be 'cylinder' or 'box', got {case['shape']!r}")
    if args.modes < 1:
        raise ConfigError(f"--modes must be >= 1, got {args.modes}")
    if args.levels < 2:
        raise ConfigError(f"--levels must be >= 2 (three meshes for Richardson), got {args.levels}")
    if args.damping < 0:
        raise ConfigError(f"--damping must be >= 0, got {args.damping}")
    return case


def compute(case: dict, n_modes: int = 6, damping: float = 0.0,
            disc: th.Discretisation = th.Discretisation(), method: str = "auto") -> dict:
    """The theory result as a JSON-ready dictionary (see ``python -m compare theory --help``)."""
    rho, g, length, amp = case["rho"], case["g"], case["length"], case["amplitude"]
    theory = None
    if case["shape"] == "cylinder":
        theory = th.cylinder_theory(case["radius"], case["fill"], n_modes, rho, g, disc)
        modes = theory.modes
        scale = case["radius"]
        lam_def = "omega_n^2 R / g"
        how = ("isoparametric P2 finite elements on the half section (gmsh), static condensation "
               f"onto the free surface, {disc.levels + 1} nested levels, Richardson extrapolation")
        section = {"radius_m": case["radius"], "fill": case["fill"],
                   "depth_m": 2 * case["radius"] * case["fill"],
                   "free_surface_width_m": 2 * th.free_surface_half_width(case["radius"], case["fill"])}
    else:
        depth = case["fill"] * case["height"]
        scale = case["width"] / 2
        lam_def = "omega_n^2 (W/2) / g"
        section = {"width_m": case["width"], "depth_m": depth}
        if method == "fe":
            theory = th.box_fe_theory(case["width"], depth, n_modes, rho, g, disc)
            modes = theory.modes
            how = "P2 finite elements (as for the cylinder), Richardson extrapolation"
        else:
            modes = th.box_modes(case["width"], depth, n_modes, rho, g)
            how = "closed form: omega_n^2 = g k_n tanh(k_n h), k_n = n pi / W, n odd"
    freqs = [float(f) for f in case["frequency"]]
    amp_undamped = th.force_amplitude(modes, freqs, amp, length)
    phase = th.force_phase(modes, freqs)
    forces, phases, notes = {}, {}, {}
    for f, a, ph in zip(freqs, amp_undamped, phase):
        n = th.resonant_mode(modes, 2 * math.pi * f)
        if n is not None or not math.isfinite(a):
            forces[fkey(f)] = (f"resonance: f equals natural frequency f_{n + 1} = "
                               f"{modes.frequency_hz[n]:.6g} Hz; the undamped amplitude is unbounded")
            phases[fkey(f)] = None
        else:
            forces[fkey(f)] = float(a)
            phases[fkey(f)] = float(math.degrees(ph))
        near = np.abs(modes.frequency_hz - f) / modes.frequency_hz
        if near.min() < 0.02:
            k = int(near.argmin())
            notes[fkey(f)] = (f"within {100 * near[k]:.2g} % of f_{k + 1} = {modes.frequency_hz[k]:.5g} Hz:"
                              " undamped linear theory is not a prediction of the nonlinear, damped force")
    out = {
        "case": {"shape": case["shape"], **section, "length_m": length, "amplitude_m": amp,
                 "rho_kg_m3": rho, "g_m_s2": g},
        "method": how,
        "reduction": "2D cross-section per metre, times the tank length (exact for sway, SPEC 5)",
        "liquid_mass_kg": float(modes.liquid_mass * length),
        "natural_frequencies_hz": [float(v) for v in modes.frequency_hz],
        "lambda": [float(v) for v in modes.kappa * scale],
        "lambda_definition": lam_def,
        "modal_mass_fraction": [float(v) for v in modes.mass_fraction],
        "modal_mass_kg": [float(v) for v in modes.modal_mass * length],
        "non_sloshing_mass_fraction": float(1.0 - modes.mass_fraction.sum()),
        "impulsive_mass_fraction": float(modes.impulsive_mass / modes.liquid_mass),
        "force_amplitude_n": forces,
        "force_phase_deg": phases,
        "force_definition": "undamped steady |F| = m_L w^2 A |1 + sum_n (m_n/m_L) w^2/(w_n^2 - w^2)|; "
                            "phase of F relative to x = A sin(w t)",
        "start_impulse_n_s": {fkey(f): float(-(modes.liquid_mass - modes.modal_mass.sum())
                                             * length * amp * 2 * math.pi * f) for f in freqs},
    }
    if damping > 0:
        out["damping_ratio"] = damping
        out["force_amplitude_damped_n"] = {
            fkey(f): float(a) for f, a in
            zip(freqs, th.force_amplitude(modes, freqs, amp, length, zeta=damping))}
    if notes:
        out["notes"] = notes
    if theory is not None:
        out["convergence"] = {
            k: {"value": e.value, "finest": e.finest, "observed_order": e.order,
                "error_estimate": e.error, "significant_digits": round(e.significant_digits, 2),
                "levels": [_level_value(theory, k, i, scale) for i in range(len(theory.levels))]}
            for k, e in theory.convergence.items()}
        out["convergence_h_m"] = theory.h
        out["min_significant_digits_reported_modes"] = round(min(
            e.significant_digits for k, e in theory.convergence.items()
            if k.startswith(("lambda_", "mass_fraction_")) and int(k.rsplit("_", 1)[1]) <= 4), 2)
    if case["shape"] == "cylinder" and abs(case["fill"] - 0.5) < 1e-12:
        lam1 = out["lambda"][0]
        out["published_check"] = {
            "quantity": "lambda_1 of the half-full circle",
            "published": PUBLISHED_HALF_FULL_LAMBDA_1,
            "source": "McIver 1989, J. Fluid Mech. 201:243-257; Faltinsen & Timokha 2009, Sloshing",
            "computed": lam1, "relative_difference": lam1 / PUBLISHED_HALF_FULL_LAMBDA_1 - 1}
    return out


def _level_value(theory, key, i, scale):
    lv = theory.levels[i]
    if key.startswith("lambda_"):
        return float(lv.kappa[int(key.split("_")[1]) - 1] * scale)
    if key.startswith("mass_fraction_"):
        return float(lv.mass_fraction[int(key.split("_")[2]) - 1])
    return float(lv.impulsive_mass / lv.liquid_mass)


def format_table(out: dict, convergence: bool) -> str:
    c = out["case"]
    lines = [f"Linear sloshing theory — {c['shape']}, " +
             ", ".join(f"{k} = {v:g}" for k, v in c.items() if isinstance(v, float)),
             f"method: {out['method']}",
             f"liquid mass m_L = {out['liquid_mass_kg']:.6g} kg (whole tank)", "",
             f"{'mode':>4} {'f_n [Hz]':>12} {'lambda':>12} {'m_n/m_L':>12} {'m_n [kg]':>10}"]
    for i, (f, lam, mf, mk) in enumerate(zip(out["natural_frequencies_hz"], out["lambda"],
                                             out["modal_mass_fraction"], out["modal_mass_kg"])):
        lines.append(f"{i + 1:>4} {f:>12.7g} {lam:>12.7g} {mf:>12.6g} {mk:>10.5g}")
    lines += [f"lambda = {out['lambda_definition']}; non-sloshing mass 1 - sum m_n/m_L = "
              f"{out['non_sloshing_mass_fraction']:.6g}; frozen-surface mass m_0/m_L = "
              f"{out['impulsive_mass_fraction']:.6g}", "",
              f"{'f [Hz]':>8} {'|F| [N]':>12} {'phase [deg]':>12}" +
              (f" {'|F| damped [N]':>15}  (zeta = {out['damping_ratio']:g})" if "damping_ratio" in out else "")]
    for k, v in out["force_amplitude_n"].items():
        ph = out["force_phase_deg"][k]
        damped = f" {out['force_amplitude_damped_n'][k]:>15.5g}" if "damping_ratio" in out else ""
        lines.append(f"{k:>8} {v:>12.5g} {ph:>12.4g}{damped}" if isinstance(v, float) else f"{k:>8} {v}{damped}")
    for k, v in out.get("notes", {}).items():
        lines.append(f"  note {k} Hz: {v}")
    if "published_check" in out:
        pc = out["published_check"]
        lines.append(f"\ncheck: {pc['quantity']} = {pc['computed']:.7g} vs published {pc['published']} "
                     f"({pc['source']}): relative difference {pc['relative_difference']:.2e}")
    if "convergence" in out:
        lines.append(f"convergence: >= {out['min_significant_digits_reported_modes']} significant "
                     "digits for lambda_1..4 and m_1..4/m_L (Richardson error estimate)")
    if convergence and "convergence" in out:
        hs = out["convergence_h_m"]
        lines += ["", "FE convergence (h = coarse element size at each level, m): " +
                  ", ".join(f"{h:.4g}" for h in hs)]
        head = "".join(f"{'level ' + str(i):>17}" for i in range(len(hs)))
        lines.append(f"{'quantity':<26}{head}{'order':>7}{'extrapolated':>16}{'error':>10}")
        for k, e in out["convergence"].items():
            vals = "".join(f"{v:>17.10g}" for v in e["levels"])
            lines.append(f"{k:<26}{vals}{e['observed_order']:>7.2f}{e['value']:>16.10g}"
                         f"{e['error_estimate']:>10.2e}")
    return "\n".join(lines)


def main(args) -> int:
    try:
        case = resolve_case(args)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    disc = th.Discretisation(h0_over_size=args.h0, levels=args.levels)
    out = compute(case, args.modes, args.damping, disc, args.method)
    if args.json:
        print(json.dumps(out, indent=2))
    else:
        print(format_table(out, args.convergence))
    return 0
