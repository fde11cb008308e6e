#!/usr/bin/python3
"""Heap benchmark against LIGGGHTS (docs/benchmarks-dem.md, "Peer comparison with LIGGGHTS").

Both codes run the same heap scene in one invocation, interleaved: for every run and core count, ours
(bench_dem_heap with T OpenMP threads) then LIGGGHTS (mpirun -np T), so a change of the machine's load hits
both members of a pair. Each pair gives its own ratio (LIGGGHTS time / ours) for wall and for CPU time.

Same physics and the same work on both sides: the same particles (a data file written by our bench, with
velocities), Hertz + Mindlin history + EPSD rolling, limitForce on, the LIGGGHTS damping formula, the same
dt and step count, skin 0.3 mm (half the smallest radius, our default) with a rebuild when a particle moved
more than half the skin (LIGGGHTS: neigh_modify delay 0 every 1 check yes), no output while timed (our
bench prints nothing; LIGGGHTS thermo 0 prints the first and last step only), one final dump after the
timing on both sides. Bins: LIGGGHTS bins of half the cut-off (its default) unless --lig-binsize is given;
ours are cells of one cut-off (2 r_max + skin).

Times: ours are the timed loop's wall clock and user + system time (getrusage in bench_dem_heap, after the
first step). LIGGGHTS: the wall clock is its "Loop time" of the timed run (after a `run 1`); its CPU time is
the user + system time of the whole mpirun process tree less that of the same input with `run 0` in place of
the timed run (set-up, the first step and the dump), measured in the same invocation for each core count.

  bench/dem/peer_liggghts.py [--build build/release] [--particles 20000] [--steps 60000] [--runs 3]
                             [--cores 1,2] [--restart CKPT] [--out DIR] [--nice 10] [--csv FILE]
                             [--lig-rolling epsd[,cdt]] [--lig-binsize M]
Prints one line per run and a table (markdown) at the end; raw logs under --out.
"""
import argparse
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

IN_HEAP = """atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
processors * 1 1
read_data heap.data
neighbor 0.0003 bin
neigh_modify delay 0 every 1 check yes{binsize}
fix m1 all property/global youngsModulus peratomtype 1.22e7 1.22e7
fix m2 all property/global poissonsRatio peratomtype 0.22 0.22
fix m3 all property/global coefficientRestitution peratomtypepair 2 0.18 0.17 0.17 0.17
fix m4 all property/global coefficientFriction peratomtypepair 2 0.57 0.50 0.50 0.50
fix m5 all property/global coefficientRollingFriction peratomtypepair 2 0.35 0.30 0.30 0.30
fix m6 all property/global coefficientRollingViscousDamping peratomtypepair 2 0.32 0.64 0.64 0.64
pair_style gran model hertz tangential history rolling_friction {rolling} limitForce on
pair_coeff * *
timestep {dt}
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
fix floor all wall/gran model hertz tangential history rolling_friction {rolling} primitive type 2 zplane 0.0 limitForce on
fix integr all nve/sphere
thermo_modify lost ignore norm no
thermo 0
run 1
run {nrun}
write_dump all custom heap_liggghts_{tag}.dump id radius x y z modify sort id
"""


def children_cpu():
    u = resource.getrusage(resource.RUSAGE_CHILDREN)
    return u.ru_utime + u.ru_stime


def loadavg():
    with open("/proc/loadavg") as f:
        return f.read().split()[0]


def run_cmd(cmd, cwd, log):
    c0 = children_cpu()
    t0 = time.monotonic()
    with open(log, "w") as f:
        r = subprocess.run(cmd, cwd=cwd, stdout=f, stderr=subprocess.STDOUT)
    wall = time.monotonic() - t0
    cpu = children_cpu() - c0
    if r.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))} failed with {r.returncode}; see {log}")
    return wall, cpu


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default="build/release")
    ap.add_argument("--particles", type=int, default=20000)
    ap.add_argument("--steps", type=int, default=60000)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--cores", default="1,2")
    ap.add_argument("--restart", default="", help="checkpoint of bench_dem_heap --checkpoint-out")
    ap.add_argument("--out", default="/tmp/stockline-peer")
    ap.add_argument("--nice", type=int, default=10, help="niceness of both codes' runs")
    ap.add_argument("--lig-binsize", type=float, default=0.0, help="LIGGGHTS neigh_modify binsize, m")
    ap.add_argument("--csv", default="", help="also write every run's row to this CSV file")
    ap.add_argument("--lig-rolling", default="epsd",
                    help="LIGGGHTS rolling models to run after ours in each pair, e.g. epsd,cdt (cdt: see the docs)")
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    bench = Path(a.build).resolve() / "bench/dem/bench_dem_heap"
    lig = shutil.which("liggghts")
    if not lig:
        sys.exit("liggghts not found (Debian package liggghts: apt-get install -y liggghts)")
    cores = [int(c) for c in a.cores.split(",")]
    nice = ["nice", "-n", str(a.nice)] if a.nice else []
    restart = ["--restart", str(Path(a.restart).resolve())] if a.restart else []

    # The shared data file (and dt) from a one-step run of ours.
    line = subprocess.run([str(bench), "--particles", str(a.particles), "--steps", "1", "--threads", "1",
                           "--write-data", str(out / "heap.data")] + restart,
                          check=True, capture_output=True, text=True).stdout
    dt = re.search(r"dt_s=(\S+)", line).group(1)
    data = (out / "heap.data").read_text().splitlines()
    top = max(float(l.split()[6]) for l in data if re.match(r"^\d+ 1 \S+ \S+ \S+ \S+ \S+$", l)) + 0.01
    data = [f"-0.002 {top} zlo zhi" if l.endswith("zlo zhi") else
            "-0.3 0.3 xlo xhi" if l.endswith("xlo xhi") else
            "-0.3 0.3 ylo yhi" if l.endswith("ylo yhi") else l for l in data]
    (out / "heap.data").write_text("\n".join(data) + "\n")
    binsize = f" binsize {a.lig_binsize}" if a.lig_binsize > 0 else ""

    rollings = a.lig_rolling.split(",")

    def lig_input(nrun, tag, rolling):
        name = f"in.heap_{tag}"
        (out / name).write_text(IN_HEAP.format(binsize=binsize, dt=dt, nrun=nrun, tag=tag, rolling=rolling))
        return name

    def mpirun(np_, name, log):
        return nice + ["mpirun", "--allow-run-as-root", "-np", str(np_), lig, "-in", name], log

    # LIGGGHTS set-up cost (read_data, the first step, the dump) per core count, to subtract from its CPU time.
    setup = {}
    for c in cores:
        for rl in rollings:
            cmd, log = mpirun(c, lig_input(0, f"setup{c}_{rl}", rl), out / f"liggghts_setup_{c}_{rl}.log")
            setup[c, rl] = min(run_cmd(cmd, out, log)[1] for _ in range(2))
            print(f"liggghts {rl} np={c} set-up (run 0): cpu {setup[c, rl]:.2f} s", flush=True)

    rows = []
    git = subprocess.run(["git", "-C", str(HERE), "rev-parse", "--short", "HEAD"], capture_output=True,
                         text=True).stdout.strip()
    for r in range(a.runs):
        for c in cores:
            la0 = loadavg()
            log = out / f"ours_{c}_{r}.log"
            run_cmd(nice + [str(bench), "--particles", str(a.particles), "--steps", str(a.steps), "--threads",
                            str(c), "--dump", str(out / f"ours_{c}.dump")] + restart, out, log)
            ol = log.read_text()
            ow = float(re.search(r"wall_s=(\S+)", ol).group(1))
            oc = float(re.search(r"cpu_s=(\S+)", ol).group(1))
            mem = float(re.search(r"bytes_per_particle=(\S+)", ol).group(1))
            ocont = int(re.search(r"contacts=(\d+)", ol).group(1))
            for rl in rollings:
                la1 = loadavg()
                cmd, llog = mpirun(c, lig_input(a.steps - 1, f"{c}_{rl}", rl), out / f"liggghts_{c}_{rl}_{r}.log")
                _, lcpu_all = run_cmd(cmd, out, llog)
                loop = re.findall(r"^Loop time of (\S+)", llog.read_text(), re.M)
                lw = float(loop[-1])
                lc = lcpu_all - setup[c, rl]
                la2 = loadavg()
                row = dict(run=r + 1, cores=c, rolling=rl, ours_wall=ow, ours_cpu=oc, lig_wall=lw, lig_cpu=lc,
                           wall_ratio=lw / ow, cpu_ratio=lc / oc, load=f"{la0}/{la1}/{la2}", mem=mem,
                           contacts=ocont, t=time.strftime("%H:%M", time.gmtime()))
                rows.append(row)
                print(f"run {r + 1} cores {c}: ours {ow:.1f} s wall {oc:.1f} s cpu | LIGGGHTS {rl} {lw:.1f} s wall "
                      f"{lc:.1f} s cpu | ratio wall {lw / ow:.2f} cpu {lc / oc:.2f} | load {row['load']} | "
                      f"{mem:.0f} B/particle, {ocont} contacts", flush=True)
    ang = {}
    for c in cores:
        for who, dump in [("ours", out / f"ours_{c}.dump")] + [
                (rl, out / f"heap_liggghts_{c}_{rl}.dump") for rl in rollings]:
            res = subprocess.run([sys.executable, str(HERE / "repose_angle.py"), str(dump)], capture_output=True,
                                 text=True).stdout.strip()
            ang[who, c] = re.sub(r" foot.*", "", res)
    print()
    print(f"particles={a.particles} steps={a.steps} dt={dt} git={git} restart={a.restart or 'no'} "
          f"nice={a.nice} lig_binsize={a.lig_binsize or 'default'}")
    print("| run | cores | LIGGGHTS rolling | end (UTC) | load 1 min (before ours / before LIGGGHTS / after) | "
          "ours wall / CPU | LIGGGHTS wall / CPU | ratio wall | ratio CPU |")
    print("|---|---|---|---|---|---|---|---|---|")
    for w in rows:
        print(f"| {w['run']} | {w['cores']} | {w['rolling']} | {w['t']} | {w['load']} | {w['ours_wall']:.1f} / "
              f"{w['ours_cpu']:.1f} s | {w['lig_wall']:.1f} / {w['lig_cpu']:.1f} s | {w['wall_ratio']:.2f} | "
              f"{w['cpu_ratio']:.2f} |")
    if a.csv:
        with open(a.csv, "w") as f:
            f.write("scene,steps,git,run,cores,liggghts_rolling,end_utc,load_1min,ours_wall_s,ours_cpu_s,liggghts_wall_s,"
                    "liggghts_cpu_s,ratio_wall,ratio_cpu,ours_bytes_per_particle\n")
            scene = "settled" if a.restart else "pour"
            for w in rows:
                f.write(f"{scene},{a.steps},{git},{w['run']},{w['cores']},{w['rolling']},{w['t']},{w['load']},"
                        f"{w['ours_wall']:.2f},{w['ours_cpu']:.2f},{w['lig_wall']:.2f},{w['lig_cpu']:.2f},"
                        f"{w['wall_ratio']:.3f},{w['cpu_ratio']:.3f},{w['mem']:.0f}\n")
    for c in cores:
        for rl in rollings:
            cw = [w["wall_ratio"] for w in rows if w["cores"] == c and w["rolling"] == rl]
            cc = [w["cpu_ratio"] for w in rows if w["cores"] == c and w["rolling"] == rl]
            print(f"cores {c}, LIGGGHTS {rl}: ratio wall min {min(cw):.2f} median {statistics.median(cw):.2f} max "
                  f"{max(cw):.2f}; CPU min {min(cc):.2f} median {statistics.median(cc):.2f} max {max(cc):.2f}; "
                  f"repose ours {ang['ours', c]}, LIGGGHTS {ang[rl, c]}")


if __name__ == "__main__":
    main()
