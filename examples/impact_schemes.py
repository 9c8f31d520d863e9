#!/usr/bin/env python3
"""Where the adaptive impact step's error comes from, and why parity needs a new scheme.

    python3 examples/impact_schemes.py        (standard library only, ≈ 20 s)

The goal is e_eff within 1e-4 at the default *and* a paper-size point no slower than
the paper's scheme (synchronized, Δt = 0.1 t_c). On the quickstart law (DMT Bo 8, e_n 0.8,
E 10 MPa) that scheme takes ≈ 13 steps per impact; the adaptive default spends ≈ 70
sub-steps per impact (docs/performance.md), and the rest of its run already costs
≈ 0.8 of the paper scheme's whole point. Parity therefore needs ≈ 10 force evaluations per
impact at 1e-4.

This script solves the same head-on impact as `tests/it/accuracy.rs` (1-D normal
equation with gravity and cohesion pressing in, `m δ̈ = −k δ^{3/2} − η(δ) δ̇ + (Bo + 1) m g`,
η = c δ^{1/4}, §3–§4 of docs/physics.md) in one dimension with four step rules, each with
the contact onset at δ = 0 and its end located to round-off, against an independent
reference (RK4 in the Sundman variable u = δ^{1/4}, dt = u³ ds, in which the equation is
polynomial; 2·10⁴ steps, agreeing with 4·10⁴ to 1e-14):

* `adaptive` — the engine's impact step (kick, trapezoidal drift of the Liénard momentum
  p = m δ̇ + ∫η dδ, kick; src/engine/adaptive.rs), h = τ/n;
* `matched`  — the same, with h adjusted so that the contact ends exactly on a step
  boundary (no cut last step): what remains is the interior truncation error;
* `modified` — the same with the Takahashi–Imada modified force F + h² F F'/(12 m), which
  makes a linear oscillator's frequency fourth order;
* `yoshida`, `suzuki` — the engine's step composed to order 4 (3 and 5 stages per step);
* `sundman`  — classical RK4 with uniform steps in s (u = δ^{1/4}), smooth at both ends.

Measured (this machine, 2026-12-17): at 12–16 evaluations every rule errs by 2e-4–2e-3 at
e_n 0.8; `matched` shows the error of the engine's step is interior, A ≈ +0.055–0.08 in
e_eff ≈ e + A (h/τ)² (a linear oscillator's Verlet frequency error predicts
e ln(1/e) π²/24 = 0.073 at e = 0.8), not the cut at the contact end (which adds an
oscillation of ± 0.05 around it); the modified force overcorrects (the Hertz stiffness is not
constant); RK4 in the smooth variable needs ≈ 100 evaluations for 3e-4; the order-4 compositions err by
4e-4–6e-3 at 28–38 evaluations, where the engine's step errs by 2e-5–1.4e-4 (their error
constants, and the non-smooth ends, outweigh the order until ≈ 60 evaluations). Reaching 1e-4 at
≈ 10 evaluations needs an A ten times smaller, i.e. a step of order ≥ 4 in the interior
with ends treated to that order, for a force that is not smooth at them.
"""

import math

# The quickstart law (scenarios/quickstart.scn): glass, d_l = 4 mm, d_f = d_l / 7.
E, NU, RHO, D_L, G = 10e6, 0.17, 2500.0, 4e-3, 9.81
D_F = D_L / 7
E_STAR = E / (2 * (1 - NU * NU))
R_STAR = (D_L / 2 * D_F / 2) / (D_L / 2 + D_F / 2)
K = 4 / 3 * E_STAR * math.sqrt(R_STAR)  # Hertz: F = K δ^{3/2}
M = RHO * math.pi / 6 * D_F**3
V_G = math.sqrt(G * D_L)


def law(e_n, bond):
    """Dashpot coefficient c (η = c δ^{1/4}, the constant-restitution model of §4) and
    the constant push per unit mass b = (Bo + 1) g (DMT cohesion and gravity)."""
    beta = math.log(e_n) / math.sqrt(math.log(e_n) ** 2 + math.pi**2)
    c = -2 * math.sqrt(5 / 6) * beta * math.sqrt(2 * E_STAR * math.sqrt(R_STAR) * M)
    return c, (bond + 1) * G


def tau(v0):
    """Hertz contact time at v0 (the engine's τ of an impact)."""
    return 2.87 * (M * M / (K * K * v0)) ** 0.2


def rk4(f, y, h, *args):
    k1 = f(y, *args)
    k2 = f([a + h / 2 * b for a, b in zip(y, k1)], *args)
    k3 = f([a + h / 2 * b for a, b in zip(y, k2)], *args)
    k4 = f([a + h * b for a, b in zip(y, k3)], *args)
    return [a + h / 6 * (p + 2 * q + 2 * r + s) for a, p, q, r, s in zip(y, k1, k2, k3, k4)]


def sundman_rhs(y, c, b):
    """d/ds of (u, δ̇, t) with u = δ^{1/4}, dt = u³ ds: polynomial, smooth at u = 0."""
    u, v, _ = y
    u3 = u * u * u
    return [v / 4, u3 * ((-K * u**6 - c * u * v) / M + b), u3]


def sundman(v0, c, b, steps):
    """e_eff by RK4 in s over `steps` uniform steps of the estimated contact, the end u = 0
    found by bisection on the last step; (e_eff, force evaluations)."""
    dm = (5 * M * v0 * v0 / (4 * K)) ** 0.4
    h = 2.7 * tau(v0) / dm**0.75 / steps
    y, evaluations = [0.0, v0, 0.0], 0
    while evaluations < 10**6:
        try:
            y1 = rk4(sundman_rhs, y, h, c, b)
        except OverflowError:
            return math.nan, evaluations
        evaluations += 4
        if y1[0] < 0 and y[1] < 0:
            lo, hi = 0.0, h
            for _ in range(60):
                mid = (lo + hi) / 2
                lo, hi = (mid, hi) if rk4(sundman_rhs, y, mid, c, b)[0] > 0 else (lo, mid)
            return -rk4(sundman_rhs, y, hi, c, b)[1] / v0, evaluations + 8
        y = y1
    return 0.0, evaluations


def adaptive(v0, c, b, h, modified=False, gammas=(1.0,)):
    """The engine's impact step at fixed h (composed of stages γ h for each γ in `gammas`);
    (e_eff, steps as a real number: the last one cut at the located end counts its
    fraction)."""

    def potential(d):  # ∫_0^δ η / m
        return 0.8 * c * max(d, 0.0) ** 1.25 / M

    def eta(d):
        return c * max(d, 0.0) ** 0.25 / M

    def force(d, h):  # conservative force per unit mass
        dp = max(d, 0.0)
        f = -K * dp**1.5 / M + b
        if modified:
            f += h * h / 12 * f * (-1.5 * K * dp**0.5 / M)
        return f

    def stage(d, p, h):
        half = p + h / 2 * force(d, h)
        d1 = d + h * (half - potential(d))
        for _ in range(30):  # the trapezoidal drift, solved to round-off
            r = d1 - d - h * (half - (potential(d) + potential(d1)) / 2)
            d1 -= r / (1 + h / 2 * eta(d1))
        return d1, half + h / 2 * force(d1, h)

    def step(d, p, h):
        for g in gammas:
            d, p = stage(d, p, g * h)
        return d, p

    d, p, n = 0.0, v0, 0
    while n < 10**6:
        d1, p1 = step(d, p, h)
        if d1 < 0:
            lo, hi = 0.0, h
            for _ in range(60):
                mid = (lo + hi) / 2
                lo, hi = (mid, hi) if step(d, p, mid)[0] > 0 else (lo, mid)
            d1, p1 = step(d, p, hi)
            return -(p1 - potential(d1)) / v0, n + hi / h
        d, p, n = d1, p1, n + 1
    return 0.0, n


# Symmetric compositions of the engine's step to order 4 (triple jump, Yoshida 1990; the
# 5-stage fractal, Suzuki 1990): stage weights of one step.
_G = 1 / (2 - 2 ** (1 / 3))
YOSHIDA = [_G, 1 - 2 * _G, _G]
_S = 1 / (4 - 4 ** (1 / 3))
SUZUKI = [_S, _S, 1 - 4 * _S, _S, _S]


def composed(v0, c, b, h, gammas):
    """The engine's step composed with stage weights `gammas` (each stage one force
    evaluation), the contact end located on the composed step; (e_eff, evaluations)."""
    e, steps = adaptive(v0, c, b, h, gammas=gammas)
    return e, steps * len(gammas)


def matched(v0, c, b, n):
    """`adaptive` with h adjusted until the contact ends on a step boundary."""
    h = tau(v0) / n
    e, steps = adaptive(v0, c, b, h)
    whole = max(1, round(steps))
    for _ in range(4):
        h *= steps / whole
        e, steps = adaptive(v0, c, b, h)
    return e, whole


def main():
    cases = [(0.8, 0.0, 1.0), (0.8, 8.0, 0.3), (0.8, 8.0, 1.0), (0.4, 8.0, 0.3), (0.2, 8.0, 0.5)]
    print("e_eff error (evaluations) against the Sundman reference; n = steps per τ")
    for e_n, bond, speed in cases:
        c, b = law(e_n, bond)
        v0 = speed * V_G
        reference = sundman(v0, c, b, 20000)[0]
        print(f"\ne_n {e_n}, Bo {bond:g}, v0 = {speed} v_g: e_eff = {reference:.6f}")
        for name, rule in [
            ("adaptive", lambda n: adaptive(v0, c, b, tau(v0) / n)),
            ("matched", lambda n: matched(v0, c, b, n)),
            ("modified", lambda n: adaptive(v0, c, b, tau(v0) / n, modified=True)),
        ]:
            row = []
            for n in [8, 12, 16, 24, 32, 48]:
                e, steps = rule(n)
                row.append(f"{e - reference:+.1e} ({math.ceil(steps)})")
            print(f"  {name:9}", "  ".join(row))
        for name, gammas in [("yoshida", YOSHIDA), ("suzuki", SUZUKI)]:
            row = []
            for evaluations in [12, 16, 24, 32, 48, 64]:
                n = evaluations / len(gammas)
                e, used = composed(v0, c, b, tau(v0) / n, gammas)
                row.append(f"{e - reference:+.1e} ({math.ceil(used)})")
            print(f"  {name:9}", "  ".join(row))
        row = []
        for n in [4, 8, 16, 24, 32]:
            e, evaluations = sundman(v0, c, b, n)
            row.append(f"{e - reference:+.1e} ({evaluations})")
        print(f"  {'sundman':9}", "  ".join(row))


if __name__ == "__main__":
    main()
