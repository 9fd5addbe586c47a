"""The README's speed table: ``pkm bench FILE --format json`` for every
robot file in robots/, one row each (batch poses/s, the ratio to OpenSees
measured in the same run, the single-pose and the exact-path times).

Run from the repository's root: ``python docs/speed_table.py [--poses N]``;
it prints the Markdown table. Each file is benched in a fresh process, one
after the other (the machine's other load shows in every number alike).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

ROBOTS = Path(__file__).resolve().parent.parent / "robots"


def bench(path: Path, poses: int) -> dict:
    out = subprocess.run([sys.executable, "-m", "pkmcli", "bench", str(path), "--poses", str(poses),
                          "--format", "json"], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def row(name: str, b: dict) -> str:
    ratio = "n/a" if b["ratio_vs_opensees"] is None else f"{b['ratio_vs_opensees']:.1f}×"
    exact = "n/a" if b["exact_pose_ms"] is None else f"{b['exact_pose_ms']:.3g}"
    return (f"| `{name}` | {b['poses']} | {b['batched']} | {b['poses_per_second']:,.0f} | {ratio} | "
            f"{b['single_pose_ms']:.3g} | {exact} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=2000)
    args = parser.parse_args()
    print("| file | poses | batched | batch poses/s | vs OpenSees | single pose (ms) | exact path (ms) |")
    print("|---|---|---|---|---|---|---|")
    for path in sorted(p for p in ROBOTS.iterdir() if p.suffix in (".yaml", ".urdf")):
        print(row(path.name, bench(path, args.poses)), flush=True)


if __name__ == "__main__":
    main()
