"""Soak: a long run with checkpoints, killed with SIGKILL at random instants and resumed, against
the same run left alone.

Two processes of ``rover-cosim run`` on the slalom of ``long_run.py`` (6 wheels, 5 ms, a sample a
second), each pinned to its own core: one uninterrupted without checkpoints, one with
``checkpoint_interval`` (default every simulated minute) killed ``--kills`` times at random
(each kill lands a random wall time after a random checkpoint, so also between and during
checkpoint writes) and continued with ``rover-cosim run --resume``. Prints the segments (simulated
span, wall time, resident size after 5 s/largest/last; the last samples include drawing the
run's figures), the checkpoint file's size, whether the two
results.csv are byte-identical and the key figures equal; writes ``soak.json`` and ``soak.png``
(resident size over wall time) into ``--out``.

    python benchmarks/soak.py [--hours 4] [--kills 3] [--interval 60] [--seed 1] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

from long_run import rss_mib, write_slalom

ROOT = Path(__file__).resolve().parent.parent


def _start(args: list[str], core: int) -> subprocess.Popen:
    return subprocess.Popen(["taskset", "-c", str(core), sys.executable, "-m", "orchestrator.apps.cli", "run", *args, "--quiet", "--no-report"],
                            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def _checkpoint_time(folder: Path) -> float:
    sys.path.insert(0, str(ROOT))
    from orchestrator.cosim.checkpoints import read_checkpoint

    try:
        return read_checkpoint(folder / "checkpoint.pkl")["execution"].time
    except ValueError:
        return -1.0


class Watched:
    """A process with its resident size sampled every second."""

    def __init__(self, proc: subprocess.Popen, label: str, t0: float) -> None:
        self.proc, self.label, self.t0 = proc, label, t0
        self.samples: list[tuple[float, float]] = []
        self.started = time.perf_counter()
        self.ended: float | None = None

    def sample(self) -> None:
        rss = rss_mib(self.proc.pid)  # taskset execs the command: the pid is Python's
        if rss == rss:
            self.samples.append((time.perf_counter() - self.t0, rss))
        if self.ended is None and self.proc.poll() is not None:
            self.ended = time.perf_counter()

    def summary(self) -> dict:
        sizes = [s for _, s in self.samples]
        return {"label": self.label, "wall_s": (self.ended or time.perf_counter()) - self.started,
                "rss_first": sizes[min(5, len(sizes) - 1)] if sizes else None, "rss_max": max(sizes, default=None),
                "rss_last": sizes[-1] if sizes else None, "samples": self.samples}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=4.0, help="simulated hours (default 4)")
    parser.add_argument("--kills", type=int, default=3)
    parser.add_argument("--interval", type=float, default=60.0, help="checkpoint interval [s simulated] (default 60)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", default="runs/soak")
    args = parser.parse_args()
    rng = random.Random(args.seed)
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    seconds = args.hours * 3600.0
    plain = write_slalom(out / "soak.toml", seconds, 6, output_interval=1.0)
    checkpointed = write_slalom(out / "soak_checkpoints.toml", seconds, 6, output_interval=1.0, run_keys=f"checkpoint_interval = {args.interval!r}")
    t0 = time.perf_counter()
    whole = Watched(_start([str(plain), "--out", str(out / "whole")], 0), "uninterrupted, no checkpoints", t0)
    killed_dir = out / "killed"
    targets = sorted(rng.uniform(0.05, 0.95) * seconds for _ in range(args.kills))
    segments: list[Watched] = []
    kills: list[dict] = []
    current = Watched(_start([str(checkpointed), "--out", str(killed_dir)], 1), "with checkpoints: segment 1", t0)
    checkpoint_size = 0
    for target in [*targets, None]:
        delay = None
        seen: list[tuple[float, float]] = []  # (wall, checkpoint time) at each new checkpoint
        while current.proc.poll() is None:
            current.sample()
            whole.sample()
            at = _checkpoint_time(killed_dir)
            if at >= 0 and (not seen or at != seen[-1][1]):
                seen.append((time.perf_counter(), at))
                checkpoint_size = (killed_dir / "checkpoint.pkl").stat().st_size
            if target is not None and delay is None and at >= target and len(seen) >= 2:
                # somewhere before the next checkpoint is due (or while it is written)
                delay = time.perf_counter() + rng.uniform(0.0, 0.9) * (seen[-1][0] - seen[-2][0])
            if delay is not None and time.perf_counter() >= delay and current.proc.poll() is None:
                at = _checkpoint_time(killed_dir)
                current.proc.send_signal(signal.SIGKILL)
                current.proc.wait()
                current.ended = time.perf_counter()
                kills.append({"wall_s": time.perf_counter() - t0, "last_checkpoint_s": at})
                print(f"killed at wall {kills[-1]['wall_s']:.0f} s, last checkpoint at t = {at:g} s", flush=True)
                break
            time.sleep(1.0)
        current.sample()
        segments.append(current)
        if current.proc.returncode not in (0, -signal.SIGKILL):
            raise RuntimeError(f"{current.label} failed ({current.proc.returncode}): {current.proc.stderr.read()[-2000:]}")
        if current.proc.returncode == 0:
            break
        current = Watched(_start(["--resume", str(killed_dir)], 1), f"with checkpoints: segment {len(segments) + 1}", t0)
    while whole.proc.poll() is None:
        whole.sample()
        time.sleep(1.0)
    whole.sample()
    if whole.proc.returncode != 0:
        raise RuntimeError(f"the uninterrupted run failed: {whole.proc.stderr.read()[-2000:]}")
    same = (out / "whole" / "results.csv").read_bytes() == (killed_dir / "results.csv").read_bytes()
    first, second = (json.loads((out / d / "summary.json").read_text()) for d in ("whole", "killed"))
    report = {
        "simulated_s": seconds, "checkpoint_interval_s": args.interval, "kills": kills, "checkpoint_bytes": checkpoint_size,
        "results_identical": same, "key_figures_equal": first["key_figures"] == second["key_figures"],
        "results_mib": (out / "whole" / "results.csv").stat().st_size / 2**20,
        "runs": [whole.summary(), *(s.summary() for s in segments)],
    }
    (out / "soak.json").write_text(json.dumps(report, indent=1) + "\n")
    print(f"\n{args.hours:g} h simulated, checkpoints every {args.interval:g} s, {len(kills)} SIGKILLs; "
          f"checkpoint file {checkpoint_size / 2**20:.2f} MiB")
    print("| run | wall [s] | RSS after 5 s [MiB] | largest RSS [MiB] | last RSS [MiB] |")
    print("|---|---|---|---|---|")
    for r in report["runs"]:
        print(f"| {r['label']} | {r['wall_s']:.0f} | {r['rss_first']:.1f} | {r['rss_max']:.1f} | {r['rss_last']:.1f} |")
    print(f"results.csv ({report['results_mib']:.1f} MiB) byte-identical: {same}; key figures equal: {report['key_figures_equal']}")
    _plot(report, out / "soak.png")


def _plot(report: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 3.5))
    for r in report["runs"]:
        if r["samples"]:
            t, rss = zip(*r["samples"])
            ax.plot([x / 60 for x in t], rss, label=r["label"])
    for k in report["kills"]:
        ax.axvline(k["wall_s"] / 60, color="k", lw=0.8, ls=":")
    ax.set_xlabel("wall time [min]")
    ax.set_ylabel("resident size [MiB]")
    ax.set_title(f"{report['simulated_s'] / 3600:g} h simulated; dotted: SIGKILL, then --resume")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    os.environ.setdefault("PYTHONHASHSEED", "0")
    main()
