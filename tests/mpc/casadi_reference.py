"""Independent reference for the MPC engine: the reactor test NLP built with CasADi, solved by IPOPT.

The Rust test `sqp::tests::reactor_optimum_agrees_with_casadi_ipopt` (mpc crate) writes
the problem data as JSON to this script's stdin and compares the engine's optimum with the JSON this
script prints: {"status", "cost", "u": [...], "x": [[...], ...]}.

The NLP (identical to the engine's formulation, multiple shooting, RK4 with substeps):
    min  sum_{k<N} [ w_track (x1_k - x1_ref)^2 - price_k u_k x2_k + w_u u_k^2 ]
         + w_track (x1_N - x1_ref)^2 + rho sum_{k=1..N} s_k
    s.t. x_0 = x0,  x_{k+1} = RK4(f, x_k, u_k, dt, substeps)
         u_min <= u_k <= u_max,  |u_k - u_{k-1}| <= du  (u_{-1} = u_prev)
         x2_k <= x2_max + s_k,  s_k >= 0  (k = 1..N)
    f(x, u) = [u (1 - x1) - k1 x1^2,  -u x2 + k1 x1^2]
Initial guess: u held at u_prev (clamped), states simulated, slacks fitted (as the engine does).
"""
import json
import sys

import casadi as ca


def rk4(f, x, u, dt, substeps):
    h = dt / substeps
    for _ in range(substeps):
        k1 = f(x, u)
        k2 = f(x + 0.5 * h * k1, u)
        k3 = f(x + 0.5 * h * k2, u)
        k4 = f(x + h * k3, u)
        x = x + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def solve(d):
    n, k1 = d["N"], d["k1"]

    def f(x, u):
        r = k1 * x[0] ** 2
        return ca.vertcat(u * (1 - x[0]) - r, -u * x[1] + r)

    X = [ca.MX.sym(f"x{k}", 2) for k in range(n + 1)]
    U = [ca.MX.sym(f"u{k}") for k in range(n)]
    S = [ca.MX.sym(f"s{k}") for k in range(1, n + 1)]
    cost = 0
    g, lbg, ubg = [], [], []
    g.append(X[0] - ca.DM(d["x0"]))
    lbg += [0, 0]
    ubg += [0, 0]
    for k in range(n):
        cost += d["w_track"] * (X[k][0] - d["x1_ref"]) ** 2
        cost += -d["price"][k] * U[k] * X[k][1] + d["w_u"] * U[k] ** 2
        g.append(rk4(f, X[k], U[k], d["dt"], d["substeps"]) - X[k + 1])
        lbg += [0, 0]
        ubg += [0, 0]
        prev = d["u_prev"] if k == 0 else U[k - 1]
        g.append(U[k] - prev)
        lbg.append(-d["du"])
        ubg.append(d["du"])
        g.append(X[k + 1][1] - S[k])
        lbg.append(-ca.inf)
        ubg.append(d["x2_max"])
    cost += d["w_track"] * (X[n][0] - d["x1_ref"]) ** 2
    cost += d["rho"] * sum(S)

    w = ca.vertcat(*X, *U, *S)
    lbw = [-ca.inf] * (2 * (n + 1)) + [d["u_min"]] * n + [0.0] * n
    ubw = [ca.inf] * (2 * (n + 1)) + [d["u_max"]] * n + [ca.inf] * n

    # Initial guess as in the engine.
    u0 = min(max(d["u_prev"], d["u_min"]), d["u_max"])
    fx = ca.Function("F", [X[0], U[0]], [rk4(f, X[0], U[0], d["dt"], d["substeps"])])
    xs = [ca.DM(d["x0"])]
    for _ in range(n):
        xs.append(fx(xs[-1], u0))
    s0 = [max(0.0, float(x[1]) - d["x2_max"]) for x in xs[1:]]
    w0 = [float(v) for x in xs for v in ca.vertsplit(x)] + [u0] * n + s0

    nlp = {"x": w, "f": cost, "g": ca.vertcat(*g)}
    opts = {"ipopt.tol": 1e-12, "ipopt.print_level": 0, "ipopt.sb": "yes",
            # IPOPT relaxes bounds by 1e-8 by default, which moves the cost by ~1e-7 here.
            "ipopt.bound_relax_factor": 0.0, "print_time": False, "ipopt.max_iter": 500}
    solver = ca.nlpsol("ref", "ipopt", nlp, opts)
    sol = solver(x0=w0, lbx=lbw, ubx=ubw, lbg=lbg, ubg=ubg)
    wopt = sol["x"].full().ravel()
    nx = 2 * (n + 1)
    return {
        "status": solver.stats()["return_status"],
        "cost": float(sol["f"]),
        "x": [list(wopt[2 * k: 2 * k + 2]) for k in range(n + 1)],
        "u": list(wopt[nx: nx + n]),
        "iterations": solver.stats()["iter_count"],
    }


if __name__ == "__main__":
    result = solve(json.load(sys.stdin))
    # IPOPT may write to stdout; the result is the last line.
    sys.stdout.write("\n" + json.dumps(result) + "\n")
