"""The paper's solver stack on our exported EMPC instances: CasADi builds the identical NLP,
IPOPT solves it from the same initial guess.

Usage:
    python casadi_ipopt.py INSTANCE.json --fmu ies.fmu [--repeats R]
        [--hessian auto|fastest|exact|limited-memory]
    (INSTANCE.json may be "-" for stdin; several instances may be given)

The prediction model is not a Python copy of the physics: the plant's right-hand side and
outputs come from ies.fmu through CasADi's FMU import (DaeBuilder, Model Exchange; first
derivatives from fmi2GetDirectionalDerivative, second ones by CasADi's finite differences of
them). The instance document (`controllers::export`, format ies-empc-instance/1) gives the
rest:

    min  sum_{k<N} c_k(x_k, v_k) + c_N(x_N) + rho sum_{k=1..N} sum_j s_kj
    s.t. x_0 = x0
         x_{k+1} = RK4(f_k, x_k, u_k; dt, substeps)       (the model's states only)
         v_min_k <= v_k <= v_max_k
         r.min <= v_k[i] - v_{k-1}[i] <= r.max          (v_{-1} = u_prev; not where bypassed)
         lower_kj - s_kj <= x_k[j] <= upper_kj + s_kj, s_kj >= 0

where the stage decisions v_k are the model's inputs u_k followed by its auxiliary decisions
(the building set-point y_sp of the upper layer and the slow EMPC: they enter the costs only),
f_k is the plant's derivative of the model's states with every other variable held at stage
k's vectors (x, u, z, w), and c_k sums weighted squares (of a signal, or of a signal minus
another) and linear terms of named plant signals (states, inputs, outputs of the FMU,
auxiliary decisions).

Model "steady_state_rk4" (the slow EMPC, eq. 11c): the fast ("algebraic") states of stage k
are NLP variables a_k with the equality constraints f_fast(x_k, a_k, u_k) = 0 (the FMU's own
derivatives of those states), held over the RK4 step of the slow states; they start from the
engine's steady states at the guess (guess.algebraic). The alternative, a CasADi rootfinder
on the same equations inside every stage, eliminates a_k as our engine does and reaches the
same optimum; the simultaneous form is chosen because IPOPT then sees the exact sparse
Jacobian of the steady-state equations once per iteration instead of nesting a Newton solve
(with its own FMU Jacobians and convergence failures) in every function evaluation.

IPOPT's Hessian (measured on the instances of `ies bench` at 13:30 of Case 1):

- exact, from CasADi's finite differences of the FMU's directional derivatives. CasADi's
  default central stencil evaluates the FMU at u + h for an input at its maximum (the storage
  flow G_stu at 1 kg/s, 2e-5 beyond it); the FMU clamps it with fmi2Warning, which CasADi
  takes as a failed evaluation (Invalid_Number_Detected). The backward stencil ("fd_method")
  stays inside from above; from below it leaves the range only at an input converging onto
  its minimum (the storage flow at 0 at night), and a decision pinned by its bounds (a unit
  that is off) is a constant of the NLP here, never perturbed. The slow EMPC at N = 12
  converges in 17 iterations (0.85 s) and the upper layer in 23 (57 s), both to 1e-9 of the
  engine's cost;
- limited-memory (L-BFGS): from the closed loops' warm starts the whole-plant problems stop
  at 1000 iterations 1.5 to 3 % above the optimum; on the fast agents it converges and is the
  faster setting on two of three (fast2 73 against 283 ms, fast3 89 against 600 ms; fast1
  1007 against 868 ms).

`--hessian auto` (the default) takes the exact Hessian and falls back to L-BFGS when IPOPT
does not succeed with it; `--hessian fastest` runs both and reports the faster that succeeds
(what `ies bench` asks for the fast agents).

Prints one JSON object per instance (the last line of stdout is a JSON list): status, cost,
iterations, the Hessian used and the other attempts ("tried"), the repeated solve times (ms),
median and p95, and the relative cost difference to the engine's optimum in the instance.
"""
import argparse
import json
import pathlib
import statistics
import sys
import tempfile
import time
import zipfile

import casadi as ca
import numpy as np

FORMAT = "ies-empc-instance/1"


class Plant:
    """ies.fmu imported once; one CasADi function per combination of integer inputs (second
    derivatives by backward differences, see the module documentation)."""

    def __init__(self, fmu: pathlib.Path):
        self._dir = tempfile.TemporaryDirectory(prefix="ies_casadi_")
        with zipfile.ZipFile(fmu) as z:
            z.extractall(self._dir.name)
        self.dae = ca.DaeBuilder("ies", self._dir.name)
        self.x_names = list(self.dae.x())
        # DaeBuilder's inputs are the continuous inputs followed by the disturbances.
        self.u_names = list(self.dae.u())
        self.y_names = list(self.dae.y())
        self._by_z = {}

    def check(self, variables):
        if self.x_names != variables["x"]:
            raise ValueError(f"FMU states {self.x_names} differ from the instance's {variables['x']}")
        if self.u_names != variables["u"] + variables["w"]:
            raise ValueError(f"FMU inputs {self.u_names} differ from the instance's u and w")
        self.z_names = variables["z"]

    def f(self, z):
        """(x, [u; w]) -> (dx/dt, outputs) with the integer inputs fixed to z."""
        key = tuple(int(v) for v in z)
        if key not in self._by_z:
            for name, value in zip(self.z_names, key):
                self.dae.set(name, value)
            tag = "".join(str(v) for v in key)
            self._by_z[key] = self.dae.create(
                f"ies_z{tag}", ["x", "u"], ["ode", "y"], {"fd_method": "backward"})
        return self._by_z[key]


def substitute(held, own, values):
    """The full vector: held entries, the model's own ones replaced by `values`."""
    parts = [held[i] for i in range(held.shape[0])]
    for j, i in enumerate(own):
        parts[i] = values[j]
    return ca.vertcat(*parts)


def with_pinned(free, pinned, values):
    """A stage's decision vector: `values` in order where `free`, the pinned value elsewhere."""
    it = iter(values)
    return [next(it) if f else p for f, p in zip(free, pinned)]


MODELS = ("subsystem_rk4", "steady_state_rk4")


class Nlp:
    def __init__(self, inst, plant: Plant):
        if inst.get("format") != FORMAT:
            raise ValueError(f"not an instance of {FORMAT}: {inst.get('format')!r}")
        model = inst["model"]
        if model["type"] not in MODELS:
            raise ValueError(f"unsupported model type {model['type']!r}")
        plant.check(inst["variables"])
        self.inst = inst
        self.plant = plant
        self.states, self.inputs = model["states"], model["inputs"]
        self.algebraic = model.get("algebraic", []) if model["type"] == "steady_state_rk4" else []
        self.aux = model.get("aux", [])
        self.dt, self.substeps = model["dt"], model["substeps"]
        self.n = inst["horizon"]
        self.nx, self.nu, self.na = len(self.states), len(self.inputs), len(self.aux)
        self.nz = len(self.algebraic)
        self.ns = len(inst["soft_bounds"])
        self._build()

    def _signal_fn(self, z, own):
        """(x_own, u_own, x_held, u_held, w) -> (full x, full u, outputs, dx/dt of `own`)."""
        xs = ca.MX.sym("xs", len(own))
        us = ca.MX.sym("us", self.nu)
        xh = ca.MX.sym("xh", len(self.plant.x_names))
        uh = ca.MX.sym("uh", len(self.inst["variables"]["u"]))
        w = ca.MX.sym("w", len(self.inst["variables"]["w"]))
        xf = substitute(xh, own, xs)
        uf = substitute(uh, self.inputs, us)
        ode, y = self.plant.f(z)(xf, ca.vertcat(uf, w))
        dx = ca.vertcat(*[ode[i] for i in own])
        return ca.Function("signals", [xs, us, xh, uh, w], [xf, uf, y, dx])

    def _step_fn(self, signals):
        """Classical RK4 with `substeps` equal steps over dt of the model's states (inputs,
        algebraic states and held vectors fixed over the sample)."""
        xs = ca.MX.sym("xs", self.nx)
        xa = ca.MX.sym("xa", self.nz)
        us = ca.MX.sym("us", self.nu)
        xh = ca.MX.sym("xh", len(self.plant.x_names))
        uh = ca.MX.sym("uh", len(self.inst["variables"]["u"]))
        w = ca.MX.sym("w", len(self.inst["variables"]["w"]))

        def f(x):
            return signals(ca.vertcat(x, xa), us, xh, uh, w)[3][: self.nx]

        h = self.dt / self.substeps
        x = xs
        for _ in range(self.substeps):
            k1 = f(x)
            k2 = f(x + 0.5 * h * k1)
            k3 = f(x + 0.5 * h * k2)
            k4 = f(x + h * k3)
            x = x + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        return ca.Function("rk4", [xs, xa, us, xh, uh, w], [x])

    def _cost(self, cost, xf, uf, y, aux):
        def at(sig):
            kind, name = sig["kind"], sig["name"]
            if kind == "x":
                return xf[sig["index"]]
            if kind == "u":
                return uf[sig["index"]]
            if kind == "aux":
                if aux is None:
                    raise ValueError(f"auxiliary decision {name!r} in the terminal cost")
                return aux[sig["index"]]
            if kind == "y":
                return y()[self.plant.y_names.index(name)]
            raise ValueError(f"unknown signal kind {kind!r}")

        total = cost["constant"]
        for t in cost["squares"]:
            e = at(t["signal"]) - t["target"]
            if t.get("minus") is not None:
                e = e - at(t["minus"])
            total = total + t["weight"] * e**2
        for t in cost["linear"]:
            total = total + t["coef"] * at(t["signal"])
        return total

    def _build(self):
        inst, n, nx, nu, na, nz, ns = (
            self.inst, self.n, self.nx, self.nu, self.na, self.nz, self.ns)
        own = self.states + self.algebraic
        funcs = {}
        for st in inst["stages"]:
            key = tuple(st["z"])
            if key not in funcs:
                sig = self._signal_fn(key, own)
                terminal = self._signal_fn(key, self.states) if nz else sig
                funcs[key] = (sig, self._step_fn(sig), terminal)
        X = [ca.MX.sym(f"x{k}", nx) for k in range(n + 1)]
        # A decision pinned by its bounds (the inputs of a unit that is off: 0 <= u <= 0) is a
        # constant of the NLP, not a variable: CasADi's second derivatives of the FMU would
        # otherwise step it outside its range (see Plant).
        self.free = [[lo != hi for lo, hi in zip(inst["u_min"][k], inst["u_max"][k])]
                     for k in range(n)]
        Vf = [ca.MX.sym(f"v{k}", sum(f)) for k, f in enumerate(self.free)]
        V = [ca.vertcat(*with_pinned(free, [ca.MX(p) for p in inst["u_min"][k]],
                                     ca.vertsplit(Vf[k])))
             for k, free in enumerate(self.free)]
        S = [ca.MX.sym(f"s{k}", ns) for k in range(1, n + 1)]
        A = [ca.MX.sym(f"a{k}", nz) for k in range(n)] if nz else []
        cost = 0
        g, lbg, ubg = [], [], []
        inf = ca.inf
        for k in range(n + 1):
            st = inst["stages"][k]
            sig, step, terminal = funcs[tuple(st["z"])]
            xh, uh, w = ca.DM(st["x"]), ca.DM(st["u"]), ca.DM(st["w"])
            if k == n:
                # Terminal stage: the states over the held vectors, inputs held.
                held_u = ca.DM([st["u"][i] for i in self.inputs])
                out = {}

                def y(out=out, xn=X[k], held_u=held_u, xh=xh, uh=uh, w=w, terminal=terminal):
                    if "y" not in out:
                        out["y"] = terminal(xn, held_u, xh, uh, w)[2]
                    return out["y"]

                xf = substitute(xh, self.states, X[k])
                uf = substitute(uh, self.inputs, held_u)
                cost = cost + self._cost(inst["costs"][k], xf, uf, y, None)
                break
            uk, ak = V[k][:nu], V[k][nu:]
            xown = ca.vertcat(X[k], A[k]) if nz else X[k]
            xf, uf, yk, dx = sig(xown, uk, xh, uh, w)
            cost = cost + self._cost(inst["costs"][k], xf, uf, lambda yk=yk: yk, ak)
            if nz:
                # (11c): the fast states at steady state under this stage's decisions.
                g.append(dx[nx:])
                lbg += [0.0] * nz
                ubg += [0.0] * nz
            g.append(step(X[k], A[k] if nz else ca.DM.zeros(0), uk, xh, uh, w) - X[k + 1])
            lbg += [0.0] * nx
            ubg += [0.0] * nx
            if not inst["bypass_rate"][k]:
                for r in inst["rate_limits"]:
                    i = r["input"]
                    prev = inst["u_prev"][i] if k == 0 else V[k - 1][i]
                    if not (self.free[k][i] or (k > 0 and self.free[k - 1][i])):
                        # Both ends pinned: a constant, which must satisfy the limit.
                        change = inst["u_min"][k][i] - (prev if k == 0 else inst["u_min"][k - 1][i])
                        if not r["min"] - 1e-12 <= change <= r["max"] + 1e-12:
                            raise ValueError(f"stage {k}: pinned input {i} breaks its rate limit")
                        continue
                    g.append(V[k][i] - prev)
                    lbg.append(r["min"])
                    ubg.append(r["max"])
        for k in range(1, n + 1):
            for j, b in enumerate(inst["soft_bounds"]):
                xkj, skj = X[k][b["state"]], S[k - 1][j]
                if b["upper"][k - 1] is not None:
                    g.append(xkj - skj)
                    lbg.append(-inf)
                    ubg.append(b["upper"][k - 1])
                if b["lower"][k - 1] is not None:
                    g.append(xkj + skj)
                    lbg.append(b["lower"][k - 1])
                    ubg.append(inf)
        cost = cost + inst["slack_weight"] * sum(ca.sum1(s) for s in S) if ns else cost
        self.w = ca.vertcat(*X, *Vf, *S, *A)
        self.f = cost
        self.g = ca.vertcat(*g)
        self.lbg, self.ubg = lbg, ubg
        # x_0 = x0 as fixed bounds; decisions within their stage bounds; slacks non-negative;
        # algebraic states free.
        self.lbx = list(inst["x0"]) + [-inf] * (nx * n)
        self.ubx = list(inst["x0"]) + [inf] * (nx * n)
        for k, free in enumerate(self.free):
            self.lbx += [v for v, f in zip(inst["u_min"][k], free) if f]
            self.ubx += [v for v, f in zip(inst["u_max"][k], free) if f]
        self.lbx += [0.0] * (ns * n) + [-inf] * (nz * n)
        self.ubx += [inf] * (ns * n) + [inf] * (nz * n)
        guess = inst["guess"]
        self.w0 = [v for x in guess["x"] for v in x]
        self.w0 += [v for u, free in zip(guess["u"], self.free) for v, f in zip(u, free) if f]
        self.w0 += [v for s in guess["slack"] for v in s]
        if nz:
            alg = guess.get("algebraic") or []
            if len(alg) != n:
                raise ValueError("a steady_state_rk4 instance needs guess.algebraic for every stage")
            self.w0 += [v for a in alg for v in a]

    def solver(self, hessian, tol):
        opts = {
            "ipopt.tol": tol,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            # IPOPT relaxes bounds by 1e-8 by default; the engine's bounds are exact.
            "ipopt.bound_relax_factor": 0.0,
            "ipopt.max_iter": 1000,
            "ipopt.hessian_approximation": hessian,
            "print_time": False,
        }
        nlp = {"x": self.w, "f": self.f, "g": self.g}
        return ca.nlpsol(f"ies_{self.inst['kind']}", "ipopt", nlp, opts)

    def unpack(self, w):
        """States x_0..x_N and stage decisions v_0..v_{N-1} of an NLP point."""
        nx, n = self.nx, self.n
        xs = [list(w[k * nx:(k + 1) * nx]) for k in range(n + 1)]
        off = nx * (n + 1)
        vs = []
        for k, free in enumerate(self.free):
            nf = sum(free)
            vs.append(with_pinned(free, self.inst["u_min"][k], [float(v) for v in w[off:off + nf]]))
            off += nf
        return xs, vs


def percentile(values, q):
    v = sorted(values)
    return v[min(len(v) - 1, int(np.ceil(q * len(v))) - 1)]


def solve(inst, plant, repeats=5, hessian="limited-memory", tol=1e-8):
    t0 = time.perf_counter()
    nlp = Nlp(inst, plant)
    solver = nlp.solver(hessian, tol)
    build_ms = 1e3 * (time.perf_counter() - t0)
    args = dict(x0=nlp.w0, lbx=nlp.lbx, ubx=nlp.ubx, lbg=nlp.lbg, ubg=nlp.ubg)
    times, sol = [], None
    for _ in range(max(1, repeats)):
        t = time.perf_counter()
        sol = solver(**args)
        times.append(1e3 * (time.perf_counter() - t))
    stats = solver.stats()
    wopt = sol["x"].full().ravel()
    xs, us = nlp.unpack(wopt)
    cost = float(sol["f"])
    ours = inst["solution"]["plan"]
    u_diff = max(abs(a - b) for ua, ub in zip(us, ours["u"]) for a, b in zip(ua, ub))
    return {
        "kind": inst["kind"],
        "status": stats["return_status"],
        "success": bool(stats["success"]),
        "hessian": hessian,
        "iterations": stats["iter_count"],
        "cost": cost,
        "ours_cost": ours["cost"],
        "cost_rel_diff": abs(cost - ours["cost"]) / max(abs(ours["cost"]), 1e-12),
        "guess_cost": inst["guess"]["cost"],
        "max_abs_u_diff": u_diff,
        "build_ms": build_ms,
        "solve_ms": times,
        "median_ms": statistics.median(times),
        "p95_ms": percentile(times, 0.95),
        "u": us,
        "x": xs,
    }


HESSIANS = ("exact", "limited-memory")
POLICIES = ("auto", "fastest")


def _attempt(r):
    return {k: r[k] for k in ("hessian", "status", "success", "iterations", "cost", "median_ms")}


def solve_with(inst, plant, repeats=5, hessian="auto", tol=1e-8):
    """`solve` with one Hessian setting, or with a policy over both:

    - "auto": the exact Hessian; if IPOPT does not succeed with it, the limited-memory one;
    - "fastest": both, the faster of those that succeed (the exact one if neither does).

    The other attempts are listed under "tried"."""
    if hessian in HESSIANS:
        return solve(inst, plant, repeats, hessian, tol)
    if hessian not in POLICIES:
        raise ValueError(f"unknown Hessian setting {hessian!r}")
    exact = solve(inst, plant, repeats, "exact", tol)
    if hessian == "auto" and exact["success"]:
        exact["tried"] = []
        return exact
    lbfgs = solve(inst, plant, repeats, "limited-memory", tol)
    if hessian == "auto":
        best = lbfgs
    else:
        ok = [r for r in (exact, lbfgs) if r["success"]] or [exact]
        best = min(ok, key=lambda r: r["median_ms"])
    best["tried"] = [_attempt(r) for r in (exact, lbfgs) if r is not best]
    return best


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("instances", nargs="+", help="instance JSON files ('-' for stdin)")
    ap.add_argument("--fmu", required=True, type=pathlib.Path, help="ies.fmu")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--hessian", default="auto", choices=HESSIANS + POLICIES,
                    help="IPOPT's Hessian, or a policy over both (see solve_with)")
    ap.add_argument("--tol", type=float, default=1e-8)
    args = ap.parse_args(argv)
    plant = Plant(args.fmu)
    results = []
    for path in args.instances:
        text = sys.stdin.read() if path == "-" else pathlib.Path(path).read_text()
        docs = json.loads(text)
        for inst in docs if isinstance(docs, list) else [docs]:
            results.append(solve_with(inst, plant, args.repeats, args.hessian, args.tol))
    # IPOPT may write to stdout; the result is the last line.
    sys.stdout.write("\n" + json.dumps(results) + "\n")


if __name__ == "__main__":
    main()
