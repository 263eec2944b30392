#!/usr/bin/python3
"""Metric field on 1 and 2 MPI ranks: the speed-up, measured in one run.

usage: /usr/bin/python3 bench/metric_field_ranks.py build/apps/taskgeo [--mpiexec mpiexec] [--repeats 5]
                                                    [-- FIELD OPTIONS...]

Times `taskgeo metric-field` (default: the paper's 7 x 7 grid world, a 61 x 61
field, one thread per rank) as one plain process, as `mpiexec -np 1` and as
`mpiexec -np 2`, the three interleaved in every repeat so that the machine's
load falls on all alike. Wall times from outside (process start to exit,
MPI start-up included) and the field's own wall_seconds (--json: from the
computation's start to rank 0 holding every chunk), and the CPU time of the
whole process tree (launcher and ranks: what the speed-up costs, and on a
loaded machine the check that the ranks' work is the plain run's, split).
Medians over the
repeats; the speed-up is the ratio of the medians. Every run's field is
compared with the plain one's (cmp of F.npy): a speed-up of a different
answer would mean nothing.

Linux's autogroup scheduler (kernel.sched_autogroup_enabled = 1) shares the
CPU between sessions, not processes: ranks started by one mpiexec share one
session's slice, so on a machine busy with other sessions 2 ranks get what
1 process gets. --own-sessions starts every process (plain run and each
rank) through setsid, one session each, as each rank would have its own core
on a cluster.
"""
import argparse
import filecmp
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("taskgeo")
    ap.add_argument("--mpiexec", default="mpiexec")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--own-sessions", action="store_true", help="each process in its own session (setsid)")
    ap.add_argument("field", nargs="*", default=["--size", "7", "--resolution", "61", "--threads", "1"])
    a = ap.parse_args()
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_btl="self,vader", OMPI_MCA_btl_vader_single_copy_mechanism="none")
    modes = {"plain": [], "np1": [a.mpiexec, "-np", "1", "--oversubscribe"],
             "np2": [a.mpiexec, "-np", "2", "--oversubscribe"]}
    outside = {m: [] for m in modes}
    inside = {m: [] for m in modes}
    cpu = {m: [] for m in modes}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(a.repeats):
            for mode, launcher in modes.items():
                out = os.path.join(tmp, f"{mode}.npy")
                cmd = launcher + (["setsid", "--wait"] if a.own_sessions else []) + [
                    a.taskgeo, "metric-field", *a.field, "--out", out, "--json"]
                r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
                t0 = time.perf_counter()
                p = subprocess.run(cmd, env=env, capture_output=True, text=True)
                outside[mode].append(time.perf_counter() - t0)
                r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
                cpu[mode].append(r1.ru_utime + r1.ru_stime - r0.ru_utime - r0.ru_stime)
                if p.returncode != 0:
                    sys.exit(f"{' '.join(cmd)} failed: {p.stderr.strip()}")
                inside[mode].append(json.loads(p.stdout)["wall_seconds"])
                if mode != "plain" and not filecmp.cmp(out, os.path.join(tmp, "plain.npy"), shallow=False):
                    sys.exit(f"{mode}: the field differs from the plain run's")
    med = {m: (statistics.median(outside[m]), statistics.median(inside[m]), statistics.median(cpu[m])) for m in modes}
    print(f"taskgeo metric-field {' '.join(a.field)}; medians of {a.repeats} interleaved repeats"
          f"{', own sessions' if a.own_sessions else ''}, "
          f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}")
    for m in modes:
        print(f"  {m:6s} wall {med[m][0]:7.3f} s (process)  {med[m][1]:7.3f} s (field)  cpu {med[m][2]:7.3f} s")
    load = os.getloadavg()[0]
    print(f"load {load:.1f} at the end")
    print(f"speed-up 1 -> 2 ranks: {med['np1'][0] / med['np2'][0]:.2f} (process wall), "
          f"{med['np1'][1] / med['np2'][1]:.2f} (field wall); plain / np2: {med['plain'][0] / med['np2'][0]:.2f}")
    print("every field equal to the plain run's (F.npy byte for byte)")


if __name__ == "__main__":
    main()
