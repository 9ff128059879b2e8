"""ROS-free probe of SCHED_FIFO pacing on this machine: does a real-time thread at 1 kHz that is busy
--work-us per tick get stopped when ordinary processes want its CPU?

The probe pins itself to --cpu, runs under SCHED_FIFO 50 (root) on an absolute 1 ms schedule for
--duration s, busy --work-us per tick, while --hogs ordinary busy processes run (--pin-hogs: pinned
to the same CPU; else anywhere). Prints the lag of each wake-up behind its schedule (p50/p99/max ms)
and the number of lags over 20 ms. No numpy, no ROS: what it sees is the kernel and the VM.
--work-iterations N makes the work fixed instead (a Python loop of N additions, ~2000 for 0.3 ms
here) and also reports the thread CPU time that work took per tick (p50/p99/max) and the most wall
time it took beyond that CPU time: on a VM whose host takes the vCPU away, the guest counts the
stolen time as the thread's CPU time, so the same work "costs" many times its p50 on the CPU while
wall minus thread time stays small.

    sudo python3 bench/fifo_probe.py --work-us 500 --hogs 1 --pin-hogs
    sudo python3 bench/fifo_probe.py --work-us 850 --hogs 3
    sudo python3 bench/fifo_probe.py --work-iterations 2000 --hogs 0 --duration 60 --cpu 0
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time


def probe(work_s: float, duration_s: float, cpu: int, iterations: int = 0) -> tuple[list[float], list[float]]:
    """Lags (s) of a SCHED_FIFO 1 kHz loop busy work_s per tick (or, with iterations > 0, doing a
    fixed loop of that many additions), pinned to cpu; the thread CPU time (s) of each tick's work; and
    its wall time minus that CPU time (s: the time the guest knows its thread was off the CPU)."""
    os.sched_setaffinity(0, {cpu})
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(50))
    try:
        period, lags, work_cpu, off_cpu = 1e-3, [], [], []
        start = time.monotonic()
        due = start + period
        while due < start + duration_s:
            now = time.monotonic()
            if now < due:
                time.sleep(due - now)
                now = time.monotonic()
            lags.append(now - due)
            cpu0, wall0 = time.thread_time(), time.perf_counter()
            if iterations:
                total = 0
                for i in range(iterations):
                    total += i
            else:
                busy_until = time.perf_counter() + work_s
                while time.perf_counter() < busy_until:
                    pass
            work_cpu.append(time.thread_time() - cpu0)
            off_cpu.append(time.perf_counter() - wall0 - work_cpu[-1])
            due += period
    finally:
        os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
    return lags, work_cpu, off_cpu


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--work-us", type=float, default=500.0, help="busy time per tick (us)")
    parser.add_argument("--duration", type=float, default=12.0, help="seconds (default 12)")
    parser.add_argument("--cpu", type=int, default=1, help="CPU the probe is pinned to (default 1)")
    parser.add_argument("--hogs", type=int, default=1, help="ordinary busy processes (default 1)")
    parser.add_argument("--pin-hogs", action="store_true", help="pin the busy processes to the probe's CPU")
    parser.add_argument("--work-iterations", type=int, default=0, metavar="N",
                        help="fixed work per tick: a Python loop of N additions (default 0: busy --work-us)")
    args = parser.parse_args()
    hog = [sys.executable, "-c", "while True: pass"]
    if args.pin_hogs:
        hog = ["taskset", "-c", str(args.cpu), *hog]
    hogs = [subprocess.Popen(hog) for _ in range(args.hogs)]
    try:
        time.sleep(0.5)
        lags, work_cpu, off_cpu = probe(1e-6 * args.work_us, args.duration, args.cpu, args.work_iterations)
        lags, work_cpu = sorted(lags), sorted(work_cpu)
    finally:
        for h in hogs:
            h.kill()
    n = len(lags)
    work = f"{args.work_iterations} additions" if args.work_iterations else f"{args.work_us:.0f} us"
    print(f"work {work}/tick, {args.hogs} hog(s){' pinned' if args.pin_hogs else ''}, {n} ticks, load "
          f"{os.getloadavg()[0]:.2f}: lag p50 {1e3 * lags[n // 2]:.3f} p99 {1e3 * lags[int(0.99 * n)]:.3f} "
          f"max {1e3 * lags[-1]:.2f} ms, over 20 ms: {sum(x > 0.02 for x in lags)}; work's thread CPU time p50 "
          f"{1e3 * work_cpu[n // 2]:.3f} p99 {1e3 * work_cpu[int(0.99 * n)]:.3f} max {1e3 * work_cpu[-1]:.2f} ms, "
          f"its wall minus thread time max {1e3 * max(off_cpu):.3f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
