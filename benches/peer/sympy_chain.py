"""eq21 for an N-link chain, derived with sympy.physics.vector: the peer dtilde is measured against.

The same job as `dtilde`'s eq21 for N links (symbolic/src/chain.rs): the acceleration, seen from
the inertial frame A, of the point j on the last link relative to the platform point O, through a
platform frame F0 that turns relative to A and N link frames F1..FN, each turning relative to the
one before. Every frame turns by three body angles (a spherical joint: three coordinates), the
segment p_OO1 moves in F0 (three coordinate functions) and every other segment is fixed in its
link (three constants). The result is taken as its components in A, then put through sympy's
common-subexpression elimination.

Prints one JSON object a line, for each N given (default 2 4 8 16):
{"n", "derive_s", "cse_s", "cse": {"mul", "add", "other", "total"}}
(process CPU times in seconds), where `mul` counts MUL and DIV, `add` counts ADD and SUB, and
`other` the rest (NEG, POW, SIN, COS, ...) of sympy's count_ops over the CSE's definitions and
results.

Needs sympy (`pip install sympy`); it is not part of the tests.
"""

import json
import sys
import time

import sympy as sp
from sympy.physics.vector import ReferenceFrame, dynamicsymbols


def chain(n):
    """The position of j relative to O, and the inertial frame."""
    inertial = ReferenceFrame("A")
    frame = inertial
    frames = []
    for k in range(n + 1):
        angles = dynamicsymbols(f"q{k}_1:4")
        frame = frame.orientnew(f"F{k}", "Body", angles, "123")
        frames.append(frame)
    platform = frames[0]
    s = dynamicsymbols("s1:4")
    p = s[0] * platform.x + s[1] * platform.y + s[2] * platform.z
    for k in range(1, n + 1):
        a = sp.symbols(f"a{k}_1:4")
        f = frames[k]
        p = p + a[0] * f.x + a[1] * f.y + a[2] * f.z
    return p, inertial


def split(ops):
    """count_ops(visual=True) as (mul, add, other)."""
    counts = {}
    for term in sp.Add.make_args(ops):
        coeff, name = term.as_coeff_Mul()
        if name != 0:
            counts[str(name)] = counts.get(str(name), 0) + int(coeff)
    mul = counts.pop("MUL", 0) + counts.pop("DIV", 0)
    add = counts.pop("ADD", 0) + counts.pop("SUB", 0)
    return mul, add, sum(counts.values())


def measure(n):
    p, inertial = chain(n)
    start = time.process_time()
    acc = p.dt(inertial).dt(inertial)
    components = list(acc.to_matrix(inertial))
    derived = time.process_time()
    definitions, results = sp.cse(components)
    done = time.process_time()
    exprs = [rhs for _, rhs in definitions] + list(results)
    mul, add, other = split(sp.count_ops(exprs, visual=True))
    return {
        "n": n,
        "derive_s": derived - start,
        "cse_s": done - derived,
        "cse": {"mul": mul, "add": add, "other": other, "total": mul + add + other},
    }


if __name__ == "__main__":
    for arg in sys.argv[1:] or ["2", "4", "8", "16"]:
        print(json.dumps(measure(int(arg))), flush=True)
