"""`./scripts/analyze atf`: poles of the chapter-4 ATF (4.3-6) or, with --pid, (D-50)."""
import math

from wires_control.analysis.atf import ZETA_DEFAULT, chapter4_atf, pole_summary
from wires_control.analysis.cli import add_common_options


def register(subparsers):
    parser = subparsers.add_parser("atf", help="poles of the approximate transfer function (4.3-6 / D-50)")
    parser.add_argument("--omega-att-hz", type=float, required=True,
                        help="attitude (alpha) natural frequency [Hz]")
    parser.add_argument("--omega-act-hz", type=float, required=True, help="actuator natural frequency [Hz]")
    parser.add_argument("--zeta-att", type=float, default=ZETA_DEFAULT, help="attitude damping ratio")
    parser.add_argument("--zeta-act", type=float, default=ZETA_DEFAULT, help="actuator damping ratio")
    parser.add_argument("--pid", action="store_true", help="PID pseudo-input (appendix D, T = 0.161 omega)")
    add_common_options(parser)
    parser.set_defaults(func=run)


def run(args):
    num, den = chapter4_atf(2.0 * math.pi * args.omega_att_hz, 2.0 * math.pi * args.omega_act_hz,
                            args.zeta_att, args.zeta_act, pid=args.pid)
    if args.plot:
        _plot_poles(args, den)
    return pole_summary(den)


def _plot_poles(args, den):
    import os
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    poles = np.roots(den)
    os.makedirs(args.plot, exist_ok=True)
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.plot(poles.real, poles.imag, "x", markersize=9)
    ax.axvline(0.0, color="k", linewidth=0.5)
    ax.set_xlabel("Re [rad/s]")
    ax.set_ylabel("Im [rad/s]")
    ax.set_title(f"ATF poles, {args.omega_act_hz:g} Hz : {args.omega_att_hz:g} Hz"
                 + (" (PID)" if args.pid else ""))
    ax.grid(True)
    fig.tight_layout()
    fig.savefig(os.path.join(args.plot, "atf_poles.png"), dpi=120)
    plt.close(fig)
