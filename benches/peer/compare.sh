#!/usr/bin/env bash
# eq21 for N links, dtilde against sympy.physics.vector (benches/peer/sympy_chain.py), side by
# side: derivation time and kernel op counts, and their ratios.
#
#   benches/peer/compare.sh            # N = 2 4 8 16
#   benches/peer/compare.sh 2 4        # chosen N
#
# Needs python3 with sympy (`pip install sympy`). Not part of the tests, nor of .ci/run. sympy
# gets PEER_CPU_LIMIT seconds of CPU time per N (default 900), after which that N is reported
# as unfinished. PEER_SYMPY=FILE reuses the JSON lines of an earlier run of sympy_chain.py
# instead of running it again (it takes minutes at N = 8).
#
# Times: sympy's is the process CPU time of its derivation plus its `cse`, once; dtilde's the
# fastest of several runs of derivation plus kernel program (factoring, both CSEs, folding).
# Ops: sympy's count_ops of the CSE's definitions and results (mul = MUL + DIV, add = ADD +
# SUB, other = NEG, POW, SIN, COS, ...); dtilde's mul/add/neg of the optimised kernel.
set -euo pipefail
cd "$(dirname "$0")/../.."
ns=("$@")
[ ${#ns[@]} -gt 0 ] || ns=(2 4 8 16)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

cargo run --quiet --release --example chain_counts -- --json "${ns[@]}" >"$out/dtilde.jsonl"
if [ -n "${PEER_SYMPY:-}" ]; then
    cp "$PEER_SYMPY" "$out/sympy.jsonl"
else
    for n in "${ns[@]}"; do
        if ! (ulimit -t "${PEER_CPU_LIMIT:-900}" && python3 benches/peer/sympy_chain.py "$n" >>"$out/sympy.jsonl"); then
            echo "{\"n\": $n, \"unfinished_after_s\": ${PEER_CPU_LIMIT:-900}}" >>"$out/sympy.jsonl"
        fi
    done
fi

python3 - "$out/dtilde.jsonl" "$out/sympy.jsonl" <<'PY'
import json, sys
dtilde = {r["n"]: r for r in map(json.loads, open(sys.argv[1]))}
sympy = {r["n"]: r for r in map(json.loads, open(sys.argv[2]))}
print("| N | sympy derive + cse | dtilde derive + kernel | time ratio | sympy cse ops mul/add/other (total) | dtilde ops mul/add/neg (total) | op ratio |")
print("|---|---|---|---|---|---|---|")
for n in sorted(dtilde):
    d, s = dtilde[n], sympy[n]
    dt = d["kernel_ms"] / 1e3
    dops = f'{d["mul"]}/{d["add"]}/{d["neg"]} ({d["total"]})'
    if "cse" not in s:
        print(f'| {n} | unfinished after {s["unfinished_after_s"]} s of CPU | {dt * 1e3:.2f} ms | > {s["unfinished_after_s"] / dt:.0f} | | {dops} | |')
        continue
    st = s["derive_s"] + s["cse_s"]
    c = s["cse"]
    print(f'| {n} | {st:.2f} s ({s["derive_s"]:.2f} + {s["cse_s"]:.2f}) | {dt * 1e3:.2f} ms | {st / dt:.0f} | '
          f'{c["mul"]}/{c["add"]}/{c["other"]} ({c["total"]}) | {dops} | {c["total"] / d["total"]:.1f} |')
PY
