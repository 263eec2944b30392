#!/usr/bin/python3
"""The memory that reading a MetricField's arrays costs in Python.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_field_memory.py [--resolution 201] [--reads 3]

Computes the grid world's exact field (7 x 7, alpha 0.2) on RESOLUTION^2
points once and saves it; then, in a fresh interpreter (the same PYTHONPATH),
loads it and reads zeta, metric and grad READS times each, keeping every
array (as a notebook keeps its variables), plus Tr g from two reads of
metric. It reports what those reads added: the NumPy bytes tracemalloc saw
allocated (peak) and the growth of the process's peak resident set
(VmHWM, reset through /proc/self/clear_refs after loading), against the
field's own arrays. Run it with another build's module on PYTHONPATH to
compare (docs/python.md has both).
"""
import argparse
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import sys, tracemalloc
import numpy as np
import taskgeo

def vm(key):
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1]) * 1024
    raise RuntimeError(key + " missing from /proc/self/status")

field = taskgeo.MetricField.load(sys.argv[1])
reads = int(sys.argv[2])
L = len(field.axes)
n = field.gain.size
field_bytes = 8 * n * (1 + L + L * L)
with open("/proc/self/clear_refs", "w") as f:
    f.write("5")
rss_before = vm("VmRSS")
tracemalloc.start()
kept = []
for _ in range(reads):
    kept += [field.zeta, field.metric, field.grad]
trace = field.metric[..., 0, 0] + field.metric[..., 1, 1]
_, numpy_peak = tracemalloc.get_traced_memory()
tracemalloc.stop()
shared = all(np.shares_memory(kept[0], a) for a in kept[3::3])
print(f"module {taskgeo.__file__}")
print(f"points {n}, zeta+grad+gain {field_bytes / 2**20:.2f} MiB in C++; reads: {reads} x (zeta, metric, grad) + Tr g")
print(f"allocated by the reads (tracemalloc peak): {numpy_peak / 2**20:.2f} MiB")
peak = vm("VmHWM")
print(f"peak RSS during the reads {peak / 2**20:.2f} MiB, before them {rss_before / 2**20:.2f} MiB: "
      f"growth {(peak - rss_before) / 2**20:.2f} MiB")
print(f"zeta reads share one buffer: {shared}; writable: {kept[0].flags.writeable}")
"""


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--resolution", type=int, default=201, help="points per axis (default 201)")
    parser.add_argument("--reads", type=int, default=3, help="reads of each array (default 3)")
    args = parser.parse_args()
    if args.resolution < 2 or args.reads < 1:
        sys.exit("python_field_memory: --resolution must be >= 2 and --reads >= 1")
    import taskgeo

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "field.npy")
        field = taskgeo.metric_field(taskgeo.gridworld(size=7), alpha=0.2, resolution=args.resolution, progress=False)
        field.save(path)
        del field
        done = subprocess.run([sys.executable, "-c", CHILD, path, str(args.reads)])
    sys.exit(done.returncode)


if __name__ == "__main__":
    main()
