"""CasADi generation of the regressor Y_X (spec §3) as self-contained C for the FMUs.

Y_X is not transcribed from the closed form in rigid_body.py: the right-hand side of (12), (13),
``M_X d/dt(XVr) + C_X(Xω) XVr + G_X``, is written as the spec states it in (m, r, I), its
monomials m, m r_i and m r_i r_j are lifted onto θ, and Y_X is CasADi's Jacobian of the result
with respect to θ. The off-diagonal inertia entries enter the lifting on their own and must drop
out; ``build()`` checks that they do.
"""
from __future__ import annotations

import argparse
import filecmp
import sys
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

NAME = "vdc_regressor"
OUT_DIR = Path(__file__).resolve().parent / "generated"
FILES = (f"{NAME}.c", f"{NAME}.h")


def _skew(v):
    return ca.vertcat(ca.horzcat(0, -v[2], v[1]), ca.horzcat(v[2], 0, -v[0]), ca.horzcat(-v[1], v[0], 0))


def link_rhs(m, r, I, dVr, Vr, omega, g):
    """M_X dVr + C_X(ω) Vr + G_X in the spec's own (m, r, I) form."""
    S, W, E = _skew(r), _skew(omega), ca.SX.eye(3)
    M = ca.vertcat(ca.horzcat(m * E, -m * S), ca.horzcat(m * S, I - m * S @ S))
    C = ca.vertcat(ca.horzcat(m * W, -m * W @ S), ca.horzcat(m * S @ W, W @ I + I @ W - m * S @ W @ S))
    G = ca.vertcat(m * g, m * ca.cross(r, g))
    return M @ dVr + C @ Vr + G


def build() -> ca.Function:
    dVr, Vr = ca.SX.sym("dVr", 6), ca.SX.sym("Vr", 6)
    omega, g = ca.SX.sym("omega", 3), ca.SX.sym("g", 3)
    theta, I_off = ca.SX.sym("theta", 13), ca.SX.sym("I_off", 3)  # I_off = (Ixy, Ixz, Iyz)
    r = ca.SX.sym("r", 3)

    def tensor(d, o):
        return ca.vertcat(ca.horzcat(d[0], o[0], o[1]), ca.horzcat(o[0], d[1], o[2]), ca.horzcat(o[1], o[2], d[2]))

    # rhs = m R1(r) + L(I): R1 is a quadratic in r, so R1 = a0 + J r + ½ rᵀH r exactly.
    R1 = link_rhs(1, r, ca.SX.zeros(3, 3), dVr, Vr, omega, g)
    at0 = {"r": ca.DM.zeros(3)}
    a0 = ca.substitute(R1, r, at0["r"])
    J = ca.substitute(ca.jacobian(R1, r), r, at0["r"])
    Phi = tensor(theta[4:7], theta[7:10] + I_off)  # m r rᵀ in θ: θ8 = m rx ry − Ixy, ...
    I = tensor(theta[10:13], I_off)
    quad = ca.vertcat(*[0.5 * ca.sum1(ca.sum2(Phi * ca.hessian(R1[i], r)[0])) for i in range(6)])
    lifted = theta[0] * a0 + J @ theta[1:4] + quad + link_rhs(0, ca.SX.zeros(3), I, dVr, Vr, omega, g)

    Y = ca.densify(ca.jacobian(lifted, theta))
    leak = ca.Function("leak", [dVr, Vr, omega, g, theta, I_off], [ca.jacobian(lifted, I_off)])
    rng = np.random.default_rng(0)
    for _ in range(20):
        res = np.array(leak(*(rng.normal(size=n) for n in (6, 6, 3, 3, 13, 3))))
        if np.abs(res).max() > 1e-12:
            raise AssertionError("the lifted right-hand side still depends on the inertia off-diagonals")
    if ca.depends_on(Y, ca.vertcat(theta, I_off)):
        raise AssertionError("Y must not depend on θ")
    return ca.Function(NAME, [dVr, Vr, omega, g], [Y], ["dVr", "Vr", "omega", "g"], ["Y"])


def generate(out_dir: Path = OUT_DIR) -> list[Path]:
    """Write vdc_regressor.c/.h into out_dir (deterministic for a pinned CasADi)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    # in the module's arithmetic, vdc_real (fmu_types.h): double, or float in a single-precision build
    cg = ca.CodeGenerator(FILES[0], {"with_header": True, "casadi_real": "vdc_real", "casadi_int": "long long int"})
    cg.add_include("fmu_types.h", True)
    cg.add(build())
    cg.generate(str(out_dir) + "/")
    return [out_dir / f for f in FILES]


def differs_from_checked_in() -> list[str]:
    """Regenerate in a scratch folder; return the checked-in files that differ (or are missing)."""
    with tempfile.TemporaryDirectory() as tmp:
        generate(Path(tmp))
        return [f for f in FILES if not (OUT_DIR / f).exists() or not filecmp.cmp(Path(tmp) / f, OUT_DIR / f, shallow=False)]


def add_arguments(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--check", action="store_true", help="fail if the checked-in code is out of date")


def run(args) -> int:
    if args.check:
        stale = differs_from_checked_in()
        if stale:
            print(f"out of date in {OUT_DIR}: {', '.join(stale)}; run 'vdcsim codegen'", file=sys.stderr)
            return 1
        print(f"{OUT_DIR}: up to date")
        return 0
    for p in generate():
        print(p)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="vdcsim codegen", description=__doc__.splitlines()[0])
    add_arguments(ap)
    return run(ap.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
