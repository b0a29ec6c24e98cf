"""Re-learns a random sample of a finished run's learning genomes and compares the results.

    python3 benchmarks/check_run.py RUN_DIR [--sample N] [--seed S] [--jobs J]

A run folder's `checkpoint.json` keeps the fitness and step count of every genome the run
evaluated. This script draws `--sample` of its learning genomes (gene 3 = 1) at random,
learns each again with `evolve eval --seed <the run's seed>` and reports any genome whose
fitness or steps differ: a check that the code in the tree still gives the committed run.
It exits with status 1 when one differs. Only the standard library is used.
"""

from __future__ import annotations

import argparse
import json
import random
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from machine import EVOLVE, cargo


def relearn(genome: list[int], run_seed: int) -> dict:
    """The `evolve eval --json` summary of one genome under the run's seed."""
    code = ",".join(map(str, genome))
    cmd = [str(EVOLVE), "eval", "--genome", code, "--seed", str(run_seed), "--json"]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        sys.exit(f"evolve eval --genome {genome} failed: {res.stderr.strip()}")
    return json.loads(res.stdout)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path)
    ap.add_argument("--sample", type=int, default=60, help="genomes to re-learn (default 60)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the sample (default 1)")
    ap.add_argument("--jobs", type=int, default=2, help="parallel learners (default 2)")
    a = ap.parse_args()
    if a.sample < 1 or a.jobs < 1:
        ap.error(f"--sample and --jobs must be at least 1, got {a.sample} and {a.jobs}")
    cp_path = a.run_dir / "checkpoint.json"
    try:
        cp = json.loads(cp_path.read_text())
        known = [(g, e) for g, e in cp["known"] if g[2] == 1]
        run_seed = int(cp["settings"]["seed"])
    except (OSError, ValueError, KeyError, TypeError, IndexError) as e:
        sys.exit(f"{cp_path}: not a readable run checkpoint ({e})")
    cargo("build", "-q", "--release", "--bin", "evolve")
    if not known:
        sys.exit(f"{cp_path}: the run has no learning genomes to re-learn")
    picked = random.Random(a.seed).sample(known, min(a.sample, len(known)))
    differ, steps = 0, 0
    with ThreadPoolExecutor(a.jobs) as pool:
        results = pool.map(lambda ge: (ge, relearn(ge[0], run_seed)), picked)
        for (genome, kept), now in results:
            steps += now["steps"]
            if (kept["fitness"], kept["steps"]) != (now["fitness"], now["steps"]):
                differ += 1
                print(
                    f"differs: {genome}: run fitness {kept['fitness']} steps {kept['steps']}, "
                    f"now fitness {now['fitness']} steps {now['steps']}"
                )
    share = steps / sum(e["steps"] for _, e in known)
    print(
        f"{len(picked)} of {len(known)} learning genomes re-learned "
        f"({steps:.3e} steps, {share:.1%} of the run's learning): {differ} differ"
    )
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main())
