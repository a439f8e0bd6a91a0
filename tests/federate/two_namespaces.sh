#!/usr/bin/env bash
# A federation across two network namespaces, as across two machines: machine A (namespace
# ies-fed-a-PID, address 10.231.PID%200.1) runs the HELICS broker and the plant federate,
# machine B (ies-fed-b-PID, 10.231.PID%200.2) every agent of the controller; they reach each
# other over a veth pair only (no 127.0.0.1 between them). The federated per-step CSV is then
# compared with the in-process run of the same window (tests/federate/compare_csv.py: every
# column but the solve times equal as text).
#
#   sudo bash tests/federate/two_namespaces.sh OUT [PROBLEM [HOURS]]
#
# OUT must not exist. PROBLEM: P1, P2, P3 or P4 (default P2); HOURS from 13:00 (default 0.1).
# Needs root (ip netns, ip link), iproute2, `ies` ($IES_BIN, else target/release/ies), ies.fmu
# ($IES_FMU), helics_broker and libhelics.so (pip install helics; $IES_PYTHON's venv, else
# .venv). Exit status: 0 equal, 1 the CSVs differ, 2 the federation failed, 77 ip netns not
# permitted here (nothing was run).
set -euo pipefail

root=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:?usage: two_namespaces.sh OUT [PROBLEM [HOURS]]}
problem=${2:-P2}
hours=${3:-0.1}
start=13
ies=${IES_BIN:-${CARGO_TARGET_DIR:-$root/target}/release/ies}
python=${IES_PYTHON:-$root/.venv/bin/python}
broker_exe=$(dirname "$python")/helics_broker
[ -x "$ies" ] || { echo "no ies binary at $ies (set IES_BIN)" >&2; exit 2; }
[ -x "$broker_exe" ] || { echo "no helics_broker beside $python (pip install helics)" >&2; exit 2; }
[ -e "$out" ] && { echo "$out exists" >&2; exit 2; }

tag=$$
net=$((tag % 200 + 20))
ns_a=ies-fed-a-$tag
ns_b=ies-fed-b-$tag
veth_a=iesfa$tag
veth_b=iesfb$tag
addr_a=10.231.$net.1
addr_b=10.231.$net.2
port=23405

pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    # Whatever still runs inside a namespace (a broker left behind by a failed federation once
    # outlived its deleted namespace) is stopped before the namespace goes.
    local ns
    for ns in "$ns_a" "$ns_b"; do
        ip netns pids "$ns" 2>/dev/null | xargs -r kill -9 2>/dev/null || true
    done
    wait 2>/dev/null || true
    ip netns del "$ns_a" 2>/dev/null || true
    ip netns del "$ns_b" 2>/dev/null || true
}
trap cleanup EXIT

if ! ip netns add "$ns_a" 2>/dev/null; then
    echo "skipped: ip netns add is not permitted here (needs root and network namespaces)" >&2
    exit 77
fi
ip netns add "$ns_b"
ip link add "$veth_a" type veth peer name "$veth_b"
ip link set "$veth_a" netns "$ns_a"
ip link set "$veth_b" netns "$ns_b"
ip -n "$ns_a" addr add "$addr_a/24" dev "$veth_a"
ip -n "$ns_b" addr add "$addr_b/24" dev "$veth_b"
for ns in "$ns_a" "$ns_b"; do ip -n "$ns" link set lo up; done
ip -n "$ns_a" link set "$veth_a" up
ip -n "$ns_b" link set "$veth_b" up
# B reaches A over the pair, not over any loopback.
ip -n "$ns_b" route get "$addr_a" | grep -q "dev $veth_b" || {
    echo "no route from $ns_b to $addr_a over $veth_b" >&2
    exit 2
}

mkdir -p "$out"
run=(--case 1 --problems "$problem" --start-hour "$start" --hours "$hours")
# Each federate's wait for a message: far above the upper layer's cold first solve, as in
# harness/tests/federate.rs (the default 30 s ended this federation on a machine at load 12,
# and pytest runs it beside other tests).
wait_for=(--timeout 180)
# The day-ahead plan once, copied to both machines (here: one file both namespaces see), and
# the federation's roles.
mapfile -t roles < <("$ies" federate --write-plan "$out/plan.bin" "${run[@]}")
echo "roles: ${roles[*]}" >&2
agents=("${roles[@]:1}")

# Machine A: the broker and the plant.
ip netns exec "$ns_a" "$broker_exe" --coretype=zmq --federates="${#roles[@]}" \
    --localinterface="$addr_a" --port="$port" --loglevel=warning >"$out/broker.log" 2>&1 &
pids+=($!)
ip netns exec "$ns_a" "$ies" federate --role plant --broker "$addr_a:$port" \
    --interface "$addr_a" --plan "$out/plan.bin" "${wait_for[@]}" --fmu "${IES_FMU:-$root/target/fmu/ies.fmu}" \
    --out "$out/federated" "${run[@]}" >"$out/plant.log" 2>&1 &
plant=$!
pids+=($plant)
# Machine B: every agent.
agent_pids=()
for r in "${agents[@]}"; do
    ip netns exec "$ns_b" "$ies" federate --role "$r" --broker "$addr_a:$port" \
        --interface "$addr_b" --plan "$out/plan.bin" "${wait_for[@]}" "${run[@]}" >"$out/$r.log" 2>&1 &
    agent_pids+=($!)
    pids+=($!)
done
status=0
wait "$plant" || status=$?
for p in "${agent_pids[@]}"; do wait "$p" || status=$?; done
if [ "$status" -ne 0 ]; then
    echo "the federation failed (status $status); logs in $out" >&2
    tail -n 5 "$out"/*.log >&2
    exit 2
fi

# The in-process run of the same window, outside the namespaces.
"$ies" run --fmu "${IES_FMU:-$root/target/fmu/ies.fmu}" --out "$out/in-process" "${run[@]}" \
    >"$out/in-process.log" 2>&1
seed_dir=$(cd "$out/federated" && ls -d seed_*)
"$python" "$root/tests/federate/compare_csv.py" \
    "$out/federated/$seed_dir/$problem.csv" "$out/in-process/$seed_dir/$problem.csv"
