#!/usr/bin/env bash
# Peer benchmark: our `best` agent (Rust, 1 thread) against the PyTorch DQN of
# torch_dqn.py (1 thread), environment steps per second side by side in one run.
# Optional and not run in CI; see benches/peers/README.md.
#
# Usage: benches/peers/run.sh [--out FILE.json] [--rounds N]
# Environment:
#   PEERS_VENV      venv to create or reuse (default benches/peers/.venv)
#   PEERS_OUT       same as --out (the JSON of the figures; default: not written)
#   PEER_EPISODES   episodes the peer runs (default 100: the first 100 of its
#                   1000-episode schedule; it is far slower than ours)
#   PEER_SEED       the peer's seed (default 0)
#   OURS_SEEDS      seeds of our run (default 0..1: one run of 1000 episodes)
#   PEER_ROUNDS     same as --rounds: ours and the peer alternate N times, and
#                   the ratio of each round and their median are printed
#                   (default 1; a shared host's speed moves between rounds)
#   PYTHON          interpreter that creates the venv (default python3)
set -euo pipefail

usage() { sed -n '2,17p' "$0" | sed 's/^# \{0,1\}//'; }

out="${PEERS_OUT:-}"
rounds="${PEER_ROUNDS:-1}"
while [[ $# -gt 0 ]]; do
    case "$1" in
        --out) [[ $# -ge 2 ]] || { echo "--out needs a file" >&2; exit 2; }; out="$2"; shift 2 ;;
        --out=*) out="${1#--out=}"; shift ;;
        --rounds) [[ $# -ge 2 ]] || { echo "--rounds needs a count" >&2; exit 2; }; rounds="$2"; shift 2 ;;
        --rounds=*) rounds="${1#--rounds=}"; shift ;;
        -h|--help) usage; exit 0 ;;
        *) echo "unknown argument: $1 (see --help)" >&2; exit 2 ;;
    esac
done

[[ "$rounds" =~ ^[1-9][0-9]*$ ]] || { echo "--rounds (PEER_ROUNDS) must be a whole number of at least 1, not '$rounds'" >&2; exit 2; }

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
venv="${PEERS_VENV:-$here/.venv}"
peer_episodes="${PEER_EPISODES:-100}"
peer_seed="${PEER_SEED:-0}"
ours_seeds="${OURS_SEEDS:-0..1}"
python="${PYTHON:-python3}"

load_start="$(cut -d ' ' -f 1-3 /proc/loadavg 2>/dev/null || echo unknown)"
tmp="$(mktemp -d "${TMPDIR:-/tmp}/peers.XXXXXX")"
trap 'rm -rf "$tmp"' EXIT

# 1. the venv with torch, numpy and pillow (reused when it already has them)
if ! "$venv/bin/python" -c 'import torch, numpy, PIL' 2>/dev/null; then
    echo "== creating venv $venv (pip install torch numpy pillow; torch is a large download)" >&2
    "$python" -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --upgrade pip
    "$venv/bin/python" -m pip install --quiet torch numpy pillow
fi
py="$venv/bin/python"

# 2. our release binaries
echo "== cargo build --release -p bench-suite -p worldgen, and the train_rate example" >&2
(cd "$root" && cargo build --quiet --release -p bench-suite -p worldgen \
    && cargo build --quiet --release -p pathsearch-benches --example train_rate)
bin="$root/target/release"

# 3. the static world, exactly as our runs use it
"$bin/worldgen" --kind static -o "$tmp/static.png"

# 4. and 5., alternated `rounds` times: ours, `best` on one thread, training
# alone (the train_rate example: the same episodes as bench-suite run, no
# evaluation) and as `bench-suite run` (training plus its evaluations: see
# README), then the peer
for r in $(seq "$rounds"); do
    echo "== round $r of $rounds: ours: train_rate best $ours_seeds" >&2
    "$bin/examples/train_rate" best "$ours_seeds" > "$tmp/train-$r.json"
    echo "== round $r of $rounds: ours: bench-suite run --agent best --seeds $ours_seeds --threads 1" >&2
    "$bin/bench-suite" run --agent best --seeds "$ours_seeds" --threads 1 --quiet --out "$tmp/ours-$r" >/dev/null
    echo "== round $r of $rounds: peer: torch_dqn.py --episodes $peer_episodes --seed $peer_seed" >&2
    "$py" "$here/torch_dqn.py" --episodes "$peer_episodes" --seed "$peer_seed" \
        --world "$tmp/static.png" --json "$tmp/peer-$r.json" >/dev/null
done

# 6. the table and the JSON
model="$(lscpu 2>/dev/null | sed -n 's/^Model name:[[:space:]]*//p' | head -n 1)"
cores="$(nproc)"
load="$(cut -d ' ' -f 1-3 /proc/loadavg 2>/dev/null || echo unknown)"
MODEL="$model" CORES="$cores" LOAD_START="$load_start" LOAD="$load" OUT="$out" ROUNDS="$rounds" \
    "$py" - "$tmp" "$(cd "$root" && git rev-parse --short HEAD 2>/dev/null || echo unknown)" <<'EOF'
import json, os, statistics, sys
from pathlib import Path

tmp, commit = Path(sys.argv[1]), sys.argv[2]
rounds = int(os.environ["ROUNDS"])


def ours_of(ours_dir):
    summary = json.loads((ours_dir / "summary.json").read_text())
    seeds = [json.loads(p.read_text()) for p in sorted((ours_dir / "seeds").glob("*.json"))]
    return {
        "tool": "pathsearch best (Rust)",
        "episodes": sum(s["episodes"] for s in seeds),
        "env_steps": summary["env_steps"],
        "learn_steps": sum(s["learn_steps"] for s in seeds),
        "wall_s": summary["wall_s"],
        "steps_per_s": summary["env_steps"] / summary["wall_s"],
        "standard_success_mean": summary["sets"]["standard"]["success_mean"],
    }


def training_of(path):
    t = json.loads(path.read_text())
    t["tool"] = "pathsearch best, training alone (Rust)"
    return t


per_round = []
for r in range(1, rounds + 1):
    o = ours_of(tmp / f"ours-{r}")
    t = training_of(tmp / f"train-{r}.json")
    p = json.loads((tmp / f"peer-{r}.json").read_text())
    per_round.append({"ours": o, "ours_training": t, "peer": p,
                      "ratio_steps_per_s": o["steps_per_s"] / p["steps_per_s"],
                      "ratio_training_steps_per_s": t["steps_per_s"] / p["steps_per_s"]})
# the table shows the round of the median training ratio (the lower middle
# one for an even count)
ratios = [x["ratio_training_steps_per_s"] for x in per_round]
with_eval = [x["ratio_steps_per_s"] for x in per_round]
mid = sorted(range(rounds), key=lambda k: ratios[k])[(rounds - 1) // 2]
ours, peer, ratio = per_round[mid]["ours"], per_round[mid]["peer"], with_eval[mid]
training = per_round[mid]["ours_training"]
result = {
    "ours": ours,
    "ours_training": training,
    "peer": peer,
    "ratio_steps_per_s": ratio,
    "ratio_training_steps_per_s": ratios[mid],
    "rounds": per_round,
    "ratio_median": statistics.median(with_eval),
    "ratio_training_median": statistics.median(ratios),
    "machine": {"cpu": os.environ["MODEL"], "nproc": int(os.environ["CORES"]),
                "loadavg_at_start": os.environ["LOAD_START"], "loadavg_at_end": os.environ["LOAD"]},
    "commit": commit,
    "note": "ours_training: training alone, timed as the peer times its episode loop (the like-for-like "
            "ratio, ratio_training_*); ours: bench-suite run, whose wall_s includes the checkpoint and final "
            "evaluations (a lower bound on its training speed, ratio_steps_per_s and ratio_median)",
}
rows = [
    ("tool", "episodes", "env steps", "seconds", "env steps/s"),
    (training["tool"], str(training["episodes"]), str(training["env_steps"]), f"{training['wall_s']:.1f}",
     f"{training['steps_per_s']:,.0f}"),
    (ours["tool"] + ", bench-suite run with evaluations", str(ours["episodes"]), str(ours["env_steps"]),
     f"{ours['wall_s']:.1f}", f"{ours['steps_per_s']:,.0f}"),
    (f"PyTorch peer (torch {peer['torch_version']})", str(peer["episodes"]), str(peer["env_steps"]),
     f"{peer['wall_s']:.1f}", f"{peer['steps_per_s']:,.0f}"),
]
widths = [max(len(r[i]) for r in rows) for i in range(5)]
for k, r in enumerate(rows):
    print("  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))))
    if k == 0:
        print("  ".join("-" * w for w in widths))
if rounds == 1:
    print(f"\nratio ours/peer, training alone (env steps/s): {ratios[0]:.1f}x   (goal: at least 100x)")
    print(f"ratio ours/peer, bench-suite run with its evaluations: {ratio:.1f}x")
else:
    print(f"\nthe table is round {mid + 1} of {rounds}, the one of the median ratio of training alone")
    for k, x in enumerate(per_round):
        print(f"round {k + 1}: ours {x['ours_training']['steps_per_s']:,.0f} training alone, "
              f"{x['ours']['steps_per_s']:,.0f} in bench-suite run; peer {x['peer']['steps_per_s']:,.0f} "
              f"env steps/s: {x['ratio_training_steps_per_s']:.1f}x and {x['ratio_steps_per_s']:.1f}x")
    print(f"ratio ours/peer, training alone (env steps/s): median {statistics.median(ratios):.1f}x over "
          f"{rounds} rounds (range {min(ratios):.1f}-{max(ratios):.1f}x; goal: at least 100x)")
    print(f"ratio ours/peer, bench-suite run with its evaluations: median {statistics.median(with_eval):.1f}x "
          f"(range {min(with_eval):.1f}-{max(with_eval):.1f}x)")
print(f"machine: {result['machine']['cpu']}, nproc {result['machine']['nproc']}, "
      f"load average {result['machine']['loadavg_at_start']} at start, "
      f"{result['machine']['loadavg_at_end']} at end; both single-threaded; commit {commit}")
print("training alone times the episode loop as the peer does; bench-suite run's seconds also hold its "
      "checkpoint and final evaluations; the peer runs the first "
      f"{peer['episodes']} episodes of its {peer['schedule_episodes']}-episode schedule, "
      "so rates are compared, not whole runs")
out = os.environ.get("OUT")
if out:
    Path(out).write_text(json.dumps(result, indent=2) + "\n")
    print(f"wrote {out}")
EOF
