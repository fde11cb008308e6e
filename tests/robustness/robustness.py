#!/usr/bin/env python3
"""Robustness suite of the stockline CLI (docs/robustness.md).

Parts (--part, repeatable):
  configs   mutated copies of every shipped config (every kind): check-config must exit 0 (the mutation
            happens to be valid) or 2 with the file or the key named; never 1, never a signal, never a
            sanitizer report.
  data      malformed HDF5 results (wrong types, shapes, links, sizes; flipped bytes; truncations) and CSV
            tables fed to every subcommand that reads them: exit 0, 2 or 3, a 2 naming the file; no partial
            output, inputs unchanged.
  outputs   --out that is an input, a device, a FIFO, a folder, under a regular file or under /proc, for
            every subcommand: exit 2, nothing replaced.
  disk      a full disk (a 64 KiB tmpfs, and one with 0 bytes free; root only, skipped otherwise): exit 2, no
            temporary file left, an older file intact, no "wrote".
  kill      SIGKILL at random points of simulate, calibrate, study accuracy and study sweep: no partial
            file, no orphan process, the rerun ends with the result of an uninterrupted run.
  kill-simulate  the simulate case of `kill` only.
--limit N samples N inputs of the configs and data parts (the fast part of the default test run);
--limit-configs and --limit-data set it for one part, --seed draws another sample.
--sanitizer-logs DIR runs every command with sanitizer options that stop it at the first report and write
the report to DIR (a binary of the asan preset); each report counts as a crash.
Prints a summary and writes it as JSON (--report); exits 1 when any check fails.
"""
import argparse
import concurrent.futures
import hashlib
import json
import os
import random
import re
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import time

CRASH_MARKS = ("AddressSanitizer", "UndefinedBehaviorSanitizer", "runtime error:", "terminate called",
               "Traceback (most recent", "Segmentation fault", "internal error", "LeakSanitizer")


class Tally:
    def __init__(self):
        self.inputs = 0
        self.by_code = {}
        self.failures = []  # (what, why, output tail)
        self.crashes = 0
        self.exit1 = 0
        self.partial = 0
        self.overwritten = 0
        self.unnamed = 0
        self.reports = 0
        self.suppressed = 0
        self.skipped = []

    def fail(self, what, why, out=""):
        self.failures.append((what, why, out[-600:]))

    def merge(self, other):
        self.inputs += other.inputs
        for k, v in other.by_code.items():
            self.by_code[k] = self.by_code.get(k, 0) + v
        self.failures += other.failures
        self.crashes += other.crashes
        self.exit1 += other.exit1
        self.partial += other.partial
        self.overwritten += other.overwritten
        self.unnamed += other.unnamed
        self.reports += other.reports
        self.suppressed += other.suppressed
        self.skipped += other.skipped


def sha(path):
    try:
        with open(path, "rb") as f:
            return hashlib.sha256(f.read()).hexdigest()
    except OSError:
        return None


# --sanitizer-logs DIR: every command runs with these options (the binary built with the asan preset); a
# report of AddressSanitizer, UndefinedBehaviorSanitizer or LeakSanitizer, in the command or in any process
# it starts, stops that process with exit code 86 and is written to DIR/<case>.<pid>, whose text is then
# added to the command's output (and so counted as a crash, and as a sanitizer report).
SANITIZER_LOGS = None
SANITIZER_EXIT = 86
_case_ids = iter(range(1, 1 << 40))


# lsan.supp: the leaks shown to be inside libhdf5 and harmless, with the reason beside each; they are matched
# by function, so allocation stacks are unwound in full (libhdf5 has no frame pointers).
LSAN_SUPPRESSIONS = os.path.join(os.path.dirname(os.path.abspath(__file__)), "lsan.supp")


def sanitizer_env(prefix):
    common = "halt_on_error=1:exitcode=%d:log_path=%s:print_summary=1" % (SANITIZER_EXIT, prefix)
    return {"ASAN_OPTIONS": common + ":abort_on_error=0:detect_leaks=1:allocator_may_return_null=0"
                                     ":fast_unwind_on_malloc=0",
            "UBSAN_OPTIONS": common + ":print_stacktrace=1",
            "LSAN_OPTIONS": common + ":suppressions=" + LSAN_SUPPRESSIONS}


def sanitizer_reports(prefix):
    d, stem = os.path.dirname(prefix), os.path.basename(prefix) + "."
    return sorted(os.path.join(d, f) for f in os.listdir(d) if f.startswith(stem))


def run(cmd, cwd=None, timeout=120, env=None):
    e = dict(os.environ)
    e.setdefault("OMP_NUM_THREADS", "1")
    prefix = None
    if SANITIZER_LOGS:
        prefix = os.path.join(SANITIZER_LOGS, "case%06d" % next(_case_ids))
        e.update(sanitizer_env(prefix))
        with open(prefix + ".cmd", "w") as h:  # which command a report belongs to
            h.write(" ".join(cmd) + "\n")
    if env:
        e.update(env)
    try:
        p = subprocess.run(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=timeout,
                           env=e, stdin=subprocess.DEVNULL)
        code, out = p.returncode, p.stdout.decode("utf-8", "replace")
    except subprocess.TimeoutExpired as x:
        code, out = "timeout", (x.stdout or b"").decode("utf-8", "replace")
    except OSError as x:
        code, out = "not-run", str(x)
    if prefix:
        reports = [r for r in sanitizer_reports(prefix) if not r.endswith(".cmd")]
        real = 0
        for r in reports:
            text = open(r, errors="replace").read()
            if re.search(r"ERROR: |runtime error:", text):
                out += "\n[sanitizer report %s]\n" % r + text
                real += 1
            else:  # only LeakSanitizer's list of the suppressions it used (lsan.supp)
                out += "\n[sanitizer suppressed %s]\n" % r
        if not real:
            for r in reports:
                os.rename(r, r + ".suppressed")
        if not reports:
            os.remove(prefix + ".cmd")
    return code, out


def temps_in(folder):
    out = []
    for root, _dirs, files in os.walk(folder):
        for f in files:
            if re.search(r"\.tmp(-\d+)?$", f):
                out.append(os.path.join(root, f))
    return out


def check_case(t, what, cmd, allowed, names, inputs=(), out_dir=None, cwd=None, env=None, timeout=120):
    """Run one bad input; `names`: strings of which one must appear in the message of an exit 2."""
    t.inputs += 1
    before = {p: sha(p) for p in inputs}
    existing = set()
    if out_dir and os.path.isdir(out_dir):
        for root, _d, files in os.walk(out_dir):
            existing |= {os.path.join(root, f) for f in files}
    code, out = run(cmd, cwd=cwd, env=env, timeout=timeout)
    t.by_code[str(code)] = t.by_code.get(str(code), 0) + 1
    if code == "timeout":
        t.fail(what, "did not finish in %d s" % timeout, out)
        return code, out
    if code == "not-run":
        t.fail(what, "could not be started", out)
        return code, out
    if "[sanitizer report " in out:
        t.reports += 1
    if "[sanitizer suppressed " in out:
        t.suppressed += 1
    if code < 0 or code >= 128 or code == SANITIZER_EXIT or any(m in out for m in CRASH_MARKS):
        t.crashes += 1
        t.fail(what, "crash (exit %s)" % code, out)
    elif code == 1:
        t.exit1 += 1
        t.fail(what, "exit 1 on bad input", out)
    elif code not in allowed:
        t.fail(what, "exit %s, expected one of %s" % (code, sorted(allowed)), out)
    elif code == 2 and names and not any(n in out for n in names):
        t.unnamed += 1
        t.fail(what, "exit 2 without naming any of %s" % (names,), out)
    for p, h in before.items():
        if h is not None and sha(p) != h:
            t.overwritten += 1
            t.fail(what, "input %s changed" % p, out)
    if out_dir and os.path.isdir(out_dir):
        left = temps_in(out_dir)
        new = set()
        for root, _d, files in os.walk(out_dir):
            new |= {os.path.join(root, f) for f in files}
        new -= existing
        if left or (code != 0 and any(not n.endswith(".log") for n in new)):
            t.partial += 1
            t.fail(what, "left files after exit %s: %s" % (code, sorted(set(left) | new)[:5]), out)
        for f in left:
            os.remove(f)
    return code, out


# ----------------------------------------------------------------------------------------------- configs

KEY_LINE = re.compile(r'^(\s*)([A-Za-z0-9_."-]+)(\s*=\s*)(.+?)\s*(#.*)?$')
VALUE_MUTATIONS = [
    ("string", '"thirty"'), ("negative", "-1"), ("zero", "0"), ("huge", "1e300"), ("neghuge", "-1e300"),
    ("tiny", "1e-320"), ("nan", "nan"), ("inf", "inf"), ("bool", "true"), ("array", "[1, 2, 3]"),
    ("table", "{ a = 1 }"), ("bigint", "123456789012345678901234567890"), ("date", "1979-05-27"),
    ("emptystr", '""'), ("longstr", '"' + "x" * 200000 + '"'), ("float400", "1e400"),
]


def shipped_configs(src):
    out = []
    for root, _d, files in os.walk(os.path.join(src, "configs")):
        for f in sorted(files):
            if f.endswith(".toml"):
                out.append(os.path.join(root, f))
    return sorted(out)


def misspell(key, rng):
    if len(key) < 3:
        return key + "x"
    i = rng.randrange(len(key) - 1)
    return key[:i] + key[i + 1] + key[i] + key[i + 2:] if key[i] != key[i + 1] else key + "s"


def config_mutations(text, rng):
    """(label, mutated text, key) for every key line and every mutation kind."""
    lines = text.split("\n")
    out = []
    for i, line in enumerate(lines):
        m = KEY_LINE.match(line)
        if not m or line.lstrip().startswith("#"):
            continue
        indent, key, eq, value, _comment = m.groups()
        if value.startswith("[") and not value.rstrip().endswith("]"):
            continue  # a multi-line array
        if value.startswith('"""') or value.startswith("'''"):
            continue
        leaf = key.split(".")[-1].strip('"')
        for label, v in VALUE_MUTATIONS:
            out.append(("%s:%d:%s" % (key, i + 1, label),
                        "\n".join(lines[:i] + [indent + key + eq + v] + lines[i + 1:]), leaf))
        wrong = misspell(key, rng)
        out.append(("%s:%d:misspell" % (key, i + 1), "\n".join(lines[:i] + [indent + wrong + eq + value] + lines[i + 1:]),
                    wrong.split(".")[-1]))
        out.append(("%s:%d:delete" % (key, i + 1), "\n".join(lines[:i] + lines[i + 1:]), leaf))
        out.append(("%s:%d:duplicate" % (key, i + 1), "\n".join(lines[:i + 1] + [line] + lines[i + 1:]), leaf))
    # Whole-file damage.
    n = len(text)
    out.append(("truncated-half", text[: n // 2], ""))
    out.append(("truncated-mid-line", text[: max(1, n // 3)] + '"unclosed', ""))
    out.append(("nul-bytes", text[: n // 2] + "\0\0\0" + text[n // 2:], ""))
    out.append(("latin1", text + "\nname2 = \"\xe9\xff\"\n", ""))
    out.append(("deep-dotted-key", "a" + ".a" * 100000 + " = 1\n" + text, ""))
    out.append(("deep-header", "[" + "k." * 50000 + "k]\nx = 1\n" + text, ""))
    out.append(("deep-array", "x = " + "[" * 20000 + "]" * 20000 + "\n" + text, ""))
    out.append(("deep-inline", "x = " + "{a=" * 5000 + "1" + "}" * 5000 + "\n" + text, ""))
    out.append(("empty", "", ""))
    out.append(("only-comment", "# nothing\n", ""))
    out.append(("garbage", "\x01\x02binary\xff\xfe" * 50, ""))
    out.append(("kind-misspelt", re.sub(r'^kind\s*=', 'kidn =', text, flags=re.M), "kind"))
    out.append(("kind-wrong", re.sub(r'^kind\s*=\s*"[^"]*"', 'kind = "chargin"', text, flags=re.M), "kind"))
    return out


def part_configs(args, t, limit):
    rng = random.Random(2112)
    work = os.path.join(args.work, "configs")
    shutil.rmtree(work, ignore_errors=True)
    shutil.copytree(os.path.join(args.src, "configs"), os.path.join(work, "configs"))
    cases = []
    for f in shipped_configs(args.src):
        rel = os.path.relpath(f, args.src)
        with open(f, encoding="utf-8") as h:
            text = h.read()
        for k, (label, mutated, key) in enumerate(config_mutations(text, rng)):
            cases.append((rel, label, mutated, key))
    total = len(cases)
    if limit and limit < total:
        cases = (random.Random(args.seed) if args.seed is not None else rng).sample(cases, limit)
    jobs = []
    for n, (rel, label, mutated, key) in enumerate(cases):
        d = os.path.dirname(os.path.join(work, rel))
        path = os.path.join(d, "m%05d_%s" % (n, os.path.basename(rel)))
        with open(path, "w", encoding="utf-8", errors="surrogateescape") as h:
            h.write(mutated)
        names = [os.path.basename(path)] + ([key] if key else [])
        jobs.append(("check-config %s [%s]" % (rel, label), [args.stockline, "check-config", path], names, path))
    # Files that are not regular files, or cannot be read as text.
    fifo = os.path.join(work, "fifo.toml")
    os.mkfifo(fifo)
    for what, p in (("fifo", fifo), ("dev-zero", "/dev/zero"), ("folder", work), ("missing", os.path.join(work, "no.toml")),
                    ("long-name", os.path.join(work, "x" * 300 + ".toml")), ("proc", "/proc/self/status")):
        jobs.append(("check-config [%s]" % what, [args.stockline, "check-config", p], [os.path.basename(p)[:50]], p))
    big = os.path.join(work, "big.toml")
    with open(big, "w") as h:
        h.write("kind = \"growth\"\n" + "# padding\n" * 600000)
    jobs.append(("check-config [over 4 MiB]", [args.stockline, "check-config", big], ["big.toml"], big))
    # law_file of a growth config pointing at things that are not a law file.
    growth_cfg = os.path.join(work, "configs", "growth", "wu2024-scaled-furnace.toml")
    for what, p in (("fifo", fifo), ("dev-zero", "/dev/zero"), ("long", "y" * 100000)):
        jobs.append(("growth law_file [%s]" % what,
                     [args.stockline, "check-config", growth_cfg, "--set", "angles.law_file=%s" % p],
                     ["law_file", "--set", p[:40]], None))
    # --set values out of range and other command-line values.
    for v in ("1e400", "123456789012345678901234567", "-1e400"):
        jobs.append(("--set %s" % v, [args.stockline, "check-config", growth_cfg, "--set", "stock_line.nodes=%s" % v],
                     ["nodes"], None))
    jobs.append(("--set deep key", [args.stockline, "check-config", growth_cfg, "--set", "a" + ".a" * 30000 + "=1"],
                 ["--set"], None))
    scene = os.path.join(work, "configs", "scenes", "repose-coke-quick.toml")
    for v in ("-1", "18446744073709551616", "1e23", "abc"):
        jobs.append(("simulate --seed %s" % v, [args.stockline, "simulate", scene, "--seed", v, "--out",
                                                 os.path.join(work, "seed.h5")], ["seed"], None))
    for v in ("-1", "1e9", "0", "x"):
        jobs.append(("validate --nodes %s" % v, [args.stockline, "validate", "a.h5", "b.h5", "--nodes", v], ["nodes"], None))
    for v in ("0", "-1", "nan", "inf"):
        jobs.append(("refit --length-scale %s" % v, [args.stockline, "refit", os.path.join(args.src, "tests", "fit", "data", "wu2024_16cases.csv"),
                                                      "--length-scale", v, "--out", os.path.join(work, "ls.toml")],
                     ["length-scale"], None))
    # Values that could never finish, refused before anything runs.
    charging = os.path.join(args.src, "tests", "dem_scenes", "data", "tiny-charging.toml")
    for s in ("run.dt_s=1e-300", "run.dt_fraction=1e-320", "charge.mass_per_circle_kg=1e300", "chute.speed_rpm=100000",
              "run.dt_s=1e-12",
              # geometry that would start particles inside a wall: refused as bad input, not run into exit 3
              "chute.inclination_deg=0", "chute.inclination_deg=80", "furnace.sector_deg=1"):
        jobs.append(("simulate --set %s" % s, [args.stockline, "simulate", charging, "--set", s, "--out",
                                                os.path.join(work, "never.h5")], [s.split("=")[0].split(".")[-1]], None))

    def one(job):
        what, cmd, names, path = job
        tt = Tally()
        check_case(tt, what, cmd, {0, 2}, names, out_dir=None, timeout=60)
        return tt

    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as ex:
        for tt in ex.map(one, jobs):
            t.merge(tt)
    t.skipped.append("configs: %d of %d generated config mutations run" % (len(cases), total))
    if os.path.exists(os.path.join(work, "never.h5")):
        t.partial += 1
        t.fail("never.h5", "a refused run left its output")


# ---------------------------------------------------------------------------------------------- data files

def list_h5(args, f):
    code, out = run([args.bad_h5, "list", f])
    objs = []
    for line in out.splitlines():
        parts = line.split(" ")
        if parts[0] in ("G", "D") and len(parts) == 2:
            objs.append((parts[0], parts[1]))
        elif parts[0] == "A" and len(parts) == 3:
            objs.append(("A", parts[1], parts[2]))
    return objs


def h5_variants(args, src, rng, per_kind):
    """(label, op argv) for a source file."""
    objs = list_h5(args, src)
    attrs = [o for o in objs if o[0] == "A" and o[2] not in ("units", "description")]
    root_attrs = [o for o in attrs if o[1] == "/"]
    other_attrs = [o for o in attrs if o[1] != "/"]
    dsets = [o[1] for o in objs if o[0] == "D"]
    groups = [o[1] for o in objs if o[0] == "G" and o[1] != "/"]
    out = []
    for _a, p, n in root_attrs + rng.sample(other_attrs, min(len(other_attrs), 4)):
        for op in ("attr-string", "attr-array", "attr-delete", "attr-int-string"):
            out.append(("%s %s@%s" % (op, p, n), [op, p, n]))
    for d in rng.sample(dsets, min(len(dsets), per_kind)):
        for op in ("ds-string", "ds-2d", "ds-int", "ds-huge", "ds-delete", "ds-empty", "dangling", "external"):
            out.append(("%s %s" % (op, d), [op, d]))
        for v in ("nan", "1e300", "-1", "0"):
            out.append(("ds-value %s=%s" % (d, v), ["ds-value", d, v]))
    for g in rng.sample(groups, min(len(groups), 4)):
        for op in ("as-dataset", "empty-group", "dangling", "external"):
            out.append(("%s %s" % (op, g), [op, g]))
    return out


def byte_variants(src, rng, flips, dest_dir, stem):
    data = open(src, "rb").read()
    out = []
    for k in range(flips):
        b = bytearray(data)
        for _ in range(rng.choice((1, 4, 16))):
            i = rng.randrange(min(len(b), 4096) if rng.random() < 0.7 else len(b))
            b[i] ^= 1 << rng.randrange(8)
        p = os.path.join(dest_dir, "%s_flip%02d.h5" % (stem, k))
        open(p, "wb").write(bytes(b))
        out.append(("bytes-flipped %d" % k, p))
    for k, frac in enumerate((0.0, 0.01, 0.3, 0.6, 0.95)):
        p = os.path.join(dest_dir, "%s_trunc%02d.h5" % (stem, k))
        open(p, "wb").write(data[: int(len(data) * frac)])
        out.append(("truncated %.2f" % frac, p))
    p = os.path.join(dest_dir, "%s_text.h5" % stem)
    open(p, "w").write("not an hdf5 file\n")
    out.append(("text", p))
    return out


def csv_variants(src, rng, dest_dir):
    lines = open(src).read().split("\n")
    header_i = next(i for i, l in enumerate(lines) if l and not l.startswith("#"))
    out = []
    cells = ["abc", "", "nan", "inf", "1e300", "-50", "400", "1e400", "0x10", "1,2", "\"q\""]
    body = [i for i in range(header_i + 1, len(lines)) if lines[i].strip()]
    for k in range(60):
        i = rng.choice(body)
        cols = lines[i].split(",")
        j = rng.randrange(len(cols))
        cols[j] = rng.choice(cells)
        out.append(("cell %d:%d=%s" % (i + 1, j, cols[j]), lines[:i] + [",".join(cols)] + lines[i + 1:]))
    hdr = lines[header_i].split(",")
    out.append(("header misspelt", lines[:header_i] + [",".join(hdr[:-1] + [hdr[-1] + "x"])] + lines[header_i + 1:]))
    out.append(("column missing", lines[:header_i] + [",".join(c.split(",", 1)[-1] for c in [lines[header_i]])] + lines[header_i + 1:]))
    out.append(("row short", lines[:body[0]] + [",".join(lines[body[0]].split(",")[:3])] + lines[body[0] + 1:]))
    out.append(("row long", lines[:body[0]] + [lines[body[0]] + ",1,2"] + lines[body[0] + 1:]))
    out.append(("only header", lines[: header_i + 1]))
    out.append(("empty", []))
    out.append(("binary", ["\x00\x01\x02" * 100]))
    out.append(("long line", lines + ["x" * 300000]))
    res = []
    for k, (label, ls) in enumerate(out):
        p = os.path.join(dest_dir, "bad%03d.csv" % k)
        open(p, "w", encoding="utf-8").write("\n".join(ls))
        res.append((label, p))
    return res


# Every kind `plot` draws (tools/plots/).
KINDS = ("charging", "growth", "refit", "validation", "calibration", "repose", "trajectory", "accuracy-study",
         "design")


def part_data(args, t, limit):
    rng = random.Random(77)
    work = os.path.join(args.work, "data")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    # The files to damage are written by the binary under test (the golden cases' commands), so that they
    # are in the file format it writes; the stored golden files stand in for one that fails to run.
    gold = os.path.join(args.src, "tests", "golden", "data")
    srcs = {k: os.path.join(work, "good_%s.h5" % k) for k in ("charging", "growth", "refit", "validation")}
    made = {
        "charging": ([args.stockline, "simulate", os.path.join(args.src, "tests", "dem_scenes", "data", "tiny-charging.toml"),
                      "--threads", "2", "-q", "--out", srcs["charging"]], "charging-periodic.h5"),
        "growth": ([args.stockline, "growth", os.path.join(args.src, "configs", "growth", "wu2024-scaled-furnace.toml"), "-q",
                    "--out", srcs["growth"]], "growth.h5"),
        "refit": ([args.stockline, "refit", os.path.join(args.src, "tests", "fit", "data", "wu2024_16cases.csv"), "-q",
                   "--out", os.path.join(work, "good_refit.toml"), "--report", srcs["refit"]], "refit.h5"),
    }
    for k, (cmd, golden) in made.items():
        code, out = run(cmd, timeout=900)
        if code != 0 or "[sanitizer report " in out:
            t.fail("make %s result" % k, "exit %s; the stored golden file is used" % code, out)
            shutil.copy(os.path.join(gold, golden), srcs[k])
    code, out = run([args.stockline, "validate", srcs["growth"], srcs["charging"], "-q", "--out", srcs["validation"]])
    if code != 0 or "[sanitizer report " in out:
        t.fail("make validation result", "exit %s; the stored golden file is used" % code, out)
        shutil.copy(os.path.join(gold, "validate.h5"), srcs["validation"])
    calib_cfg = os.path.join(args.src, "configs", "calibration", "analytic_demo.toml")
    srcs["calibration"] = os.path.join(work, "good_calibration.h5")
    code, out = run([args.stockline, "calibrate", calib_cfg, "--out", srcs["calibration"], "-q"], timeout=300)
    if code != 0:
        t.fail("make calibration history", "exit %s" % code, out)
        del srcs["calibration"]
    growth_cfg = os.path.join(args.src, "configs", "demo", "growth.toml")

    # Each command writes into a folder of its own: the commands of one variant run side by side, and what
    # one of them wrote must not count as left behind by another.
    # Every damaged file of every kind is also given to `plot` (its PNGs in a folder of their own).
    def commands(kind, x, out_dir):
        plot = ["plot", x, "--out", os.path.join(out_dir, "plot")]
        if kind == "charging":
            return [["refit", x, "--out", os.path.join(out_dir, "refit", "c.toml")],
                    ["validate", srcs["growth"], x, "--out", os.path.join(out_dir, "validate", "v.h5")],
                    ["growth", growth_cfg, "--set", "trajectory.dem_file=%s" % x, "--out",
                     os.path.join(out_dir, "growth", "g.h5")], plot]
        if kind == "growth":
            return [["validate", x, srcs["charging"], "--out", os.path.join(out_dir, "validate", "v.h5")], plot]
        if kind == "calibration":
            h = os.path.join(out_dir, "history.h5")
            shutil.copy(x, h)
            return [["calibrate", calib_cfg, "--out", h, "-q"]]
        return [plot]

    jobs = []
    to_make = {}
    for kind, src in srcs.items():
        vdir = os.path.join(work, kind)
        os.makedirs(vdir)
        # The files that make_bad_h5 makes are made only once the jobs are chosen (to_make), so that a sample
        # (--limit) costs only the files it uses.
        variants = []
        for k, (label, op) in enumerate(h5_variants(args, src, rng, 12 if kind in ("charging", "calibration") else 5)):
            p = os.path.join(vdir, "v%04d.h5" % k)
            to_make[p] = (kind, label, [src, p] + op)
            variants.append((label, p))
        # Wrong schema: the file's `kind` names another kind of result (plot then looks for objects that
        # are not there).
        for other in KINDS:
            if other == kind:
                continue
            p = os.path.join(vdir, "kind_%s.h5" % other.replace("-", "_"))
            to_make[p] = (kind, "kind=%s" % other, [src, p, "attr-text", "/", "kind=" + other])
            variants.append(("kind=%s" % other, p))
        variants += byte_variants(src, rng, 30 if kind in ("charging", "calibration") else 10, vdir, kind)
        for label, p in variants:
            if kind == "calibration":
                cmds = [None, ["plot", p, "--out", os.path.join(vdir, "out_" + os.path.basename(p), "plot")]]
            else:
                cmds = commands(kind, p, os.path.join(vdir, "out_" + os.path.basename(p)))
            for cmd in cmds:
                if cmd and cmd[0] == "plot" and args.no_plot:
                    continue
                jobs.append((kind, label, p, cmd))
    csv_src = os.path.join(args.src, "tests", "fit", "data", "wu2024_16cases.csv")
    cdir = os.path.join(work, "csv")
    os.makedirs(cdir)
    for label, p in csv_variants(csv_src, rng, cdir):
        jobs.append(("csv", label, p, ["refit", p, "--out", os.path.join(cdir, "out_" + os.path.basename(p), "c.toml")]))
    total = len(jobs)
    if limit and limit < total:
        jobs = (random.Random(args.seed) if args.seed is not None else rng).sample(jobs, limit)

    def make(p):
        kind, label, argv = to_make[p]
        code, out = run([args.bad_h5, "make"] + argv)
        return p, code == 0, "%s: %s not made (%s)" % (kind, label, out.strip()[:100])

    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as ex:
        needed = sorted({j[2] for j in jobs if j[2] in to_make})
        unmade = set()
        for p, ok, why in ex.map(make, needed):
            if not ok:
                unmade.add(p)
                t.skipped.append(why)
    jobs = [j for j in jobs if j[2] not in unmade]
    # Every damaged HDF5 file of the chosen jobs, read object by object (read_all_h5): each read returns or
    # is an InputError.
    h5_files = sorted({j[2] for j in jobs if j[2].endswith(".h5")})
    if args.read_all:
        def read_one(f):
            tt = Tally()
            tt.inputs += 1
            code, out = run([args.read_all, f], timeout=120)
            if "[sanitizer report " in out:
                tt.reports += 1
            if code != 0 or any(m in out for m in CRASH_MARKS):
                if code != 1 or "[sanitizer report " in out:
                    tt.crashes += 1
                tt.fail("read_all_h5 %s" % os.path.relpath(f, work), "exit %s" % code, out)
            return tt

        with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as ex:
            for tt in ex.map(read_one, h5_files):
                t.merge(tt)

    def one(job):
        kind, label, p, cmd = job
        tt = Tally()
        out_dir = os.path.join(os.path.dirname(p), "out_" + os.path.basename(p))
        os.makedirs(out_dir, exist_ok=True)
        if cmd is None:  # calibration: the history is resumed from a copy
            cmd = commands(kind, p, out_dir)[0]
        elif cmd[0] == "plot":
            out_dir = cmd[cmd.index("--out") + 1]
            os.makedirs(out_dir, exist_ok=True)
        else:
            out_dir = os.path.dirname(cmd[cmd.index("--out") + 1])
            os.makedirs(out_dir, exist_ok=True)
        inputs = [p] + [c for c in cmd if c in srcs.values()]
        # plot has no physical failure; a file whose kind names another result is bad input whatever it holds.
        allowed = {0, 2, 3} if cmd[0] != "plot" else ({2} if label.startswith("kind=") else {0, 2})
        what = "%s %s [%s] %s" % (kind, cmd[0], label, os.path.basename(p))
        code, out = check_case(tt, what, [args.stockline] + cmd, allowed, [os.path.basename(p), "history.h5"],
                               inputs=inputs if kind != "calibration" else [p], out_dir=out_dir, timeout=120)
        if cmd[0] == "plot" and code == 0 and not any(f.endswith(".png") for f in os.listdir(out_dir)):
            tt.fail(what, "exit 0 without drawing a figure", out)
        return tt

    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as ex:
        for tt in ex.map(one, jobs):
            t.merge(tt)
    t.skipped.append("data: %d of %d data-file cases run" % (len(jobs), total))


# ------------------------------------------------------------------------------------------------ outputs

def part_outputs(args, t):
    work = os.path.join(args.work, "outputs")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    gold = os.path.join(args.src, "tests", "golden", "data")
    charging = os.path.join(work, "charging.h5")
    growth_h5 = os.path.join(work, "growth.h5")
    shutil.copy(os.path.join(gold, "charging-periodic.h5"), charging)
    shutil.copy(os.path.join(gold, "growth.h5"), growth_h5)
    growth_cfg = os.path.join(work, "g.toml")
    shutil.copy(os.path.join(args.src, "configs", "growth", "wu2024-scaled-furnace.toml"), growth_cfg)
    shutil.copytree(os.path.join(args.src, "configs", "published"), os.path.join(args.work, "published"),
                    dirs_exist_ok=True)
    scene = os.path.join(work, "tiny.toml")
    shutil.copy(os.path.join(args.src, "tests", "dem_scenes", "data", "tiny-charging.toml"), scene)
    fifo = os.path.join(work, "fifo")
    os.mkfifo(fifo)
    targets = [("fifo", fifo), ("folder", os.path.join(work, "adir")), ("under-file", os.path.join(charging, "x.h5")),
               ("proc", "/proc/self/stockline/x.h5")]
    os.makedirs(os.path.join(work, "adir"))
    if os.geteuid() == 0:
        dev = os.path.join(work, "full-device")
        try:
            os.mknod(dev, 0o666 | stat.S_IFCHR, os.makedev(1, 7))
            targets.append(("device", dev))
        except OSError as e:
            t.skipped.append("outputs: no device node (%s)" % e)
    subcommands = {
        "growth": (["growth", growth_cfg], [growth_cfg]),
        "validate": (["validate", growth_h5, charging], [growth_h5, charging]),
        "refit": (["refit", charging], [charging]),
        "check-config": (["check-config", growth_cfg], [growth_cfg]),
        "simulate": (["simulate", scene], [scene]),
    }
    for name, (cmd, inputs) in subcommands.items():
        for inp in inputs:
            check_case(t, "%s --out <its input %s>" % (name, os.path.basename(inp)), [args.stockline] + cmd + ["--out", inp],
                       {2}, [os.path.basename(inp), "input"], inputs=inputs)
        for what, p in targets:
            kind_before = os.stat(p).st_mode if os.path.exists(p) else None
            check_case(t, "%s --out <%s>" % (name, what), [args.stockline] + cmd + ["--out", p], {2},
                       [os.path.basename(p), "stockline", "charging.h5"], inputs=inputs)
            if kind_before is not None and stat.S_IFMT(os.stat(p).st_mode) != stat.S_IFMT(kind_before):
                t.overwritten += 1
                t.fail("%s --out <%s>" % (name, what), "the %s was replaced" % what)
    check_case(t, "growth --csv <a file>", [args.stockline, "growth", growth_cfg, "--csv", charging, "--out",
                                            os.path.join(work, "gg.h5")], {2}, ["csv", "charging.h5"], inputs=[charging])
    if os.path.exists(os.path.join(work, "gg.h5")):
        t.partial += 1
        t.fail("growth --csv <a file>", "wrote its HDF5 result although the command failed")


# ---------------------------------------------------------------------------------------------- full disk

def part_disk(args, t):
    if os.geteuid() != 0:
        t.skipped.append("disk: skipped, not running as root (a small tmpfs needs mount)")
        print("disk: skipped, not running as root", file=sys.stderr)
        return
    work = os.path.join(args.work, "disk")
    shutil.rmtree(work, ignore_errors=True)
    mnt = os.path.join(work, "mnt")
    os.makedirs(mnt)
    code, out = run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", mnt])
    if code != 0:
        t.skipped.append("disk: skipped, cannot mount a tmpfs (%s)" % out.strip()[:100])
        print("disk: skipped, cannot mount a tmpfs", file=sys.stderr)
        return
    try:
        gold = os.path.join(args.src, "tests", "golden", "data")
        growth_cfg = os.path.join(args.src, "configs", "growth", "wu2024-scaled-furnace.toml")
        calib_cfg = os.path.join(args.src, "configs", "calibration", "analytic_demo.toml")
        csv = os.path.join(args.src, "tests", "fit", "data", "wu2024_16cases.csv")
        cases = [
            ("growth", ["growth", growth_cfg, "--out", os.path.join(mnt, "r.h5")], os.path.join(mnt, "r.h5")),
            ("growth --csv", ["growth", growth_cfg, "--out", os.path.join(work, "g.h5"), "--csv", mnt], None),
            ("validate", ["validate", os.path.join(gold, "growth.h5"), os.path.join(gold, "charging-periodic.h5"), "--out",
                          os.path.join(mnt, "r.h5")], os.path.join(mnt, "r.h5")),
            ("refit", ["refit", csv, "--out", os.path.join(mnt, "r.toml")], os.path.join(mnt, "r.toml")),
            ("calibrate", ["calibrate", calib_cfg, "--out", os.path.join(mnt, "r.h5")], None),
            ("simulate", ["simulate", os.path.join(args.src, "tests", "dem_scenes", "data", "tiny-charging.toml"),
                          "--set", "charge.circles=1", "--out", os.path.join(mnt, "r.h5")], os.path.join(mnt, "r.h5")),
        ]
        for fill in ("64k tmpfs", "0 bytes free"):
            for name, cmd, older in cases:
                for f in os.listdir(mnt):
                    q = os.path.join(mnt, f)
                    shutil.rmtree(q) if os.path.isdir(q) else os.remove(q)
                if older:
                    open(older, "w").write("older complete file\n")
                if fill == "0 bytes free":
                    try:
                        with open(os.path.join(mnt, "filler"), "wb") as h:
                            while True:
                                h.write(b"\0" * 1024)
                                h.flush()
                    except OSError:
                        pass
                # A result small enough for the 64 KiB tmpfs may succeed; it must then be complete.
                allowed = {0, 2} if fill == "64k tmpfs" else {2}
                code, out = check_case(t, "%s on a full disk (%s)" % (name, fill), [args.stockline] + cmd, allowed,
                                       [mnt, "disk", "space"], out_dir=None, timeout=300)
                target = older or next((c for c in cmd if c.startswith(mnt)), None)
                if code == 0 and target and target.endswith(".h5"):
                    rc, lst = run([args.bad_h5, "list", target])
                    if rc != 0:
                        t.partial += 1
                        t.fail(name + " full disk", "exit 0 but %s is not a complete HDF5 file" % target, lst)
                left = temps_in(mnt)
                if left:
                    t.partial += 1
                    t.fail(name + " full disk", "temporary files left: %s" % left)
                if older and code != 0 and (not os.path.exists(older) or open(older).read() != "older complete file\n"):
                    t.overwritten += 1
                    t.fail(name + " full disk", "the older file was not kept")
                if code != 0 and "wrote" in out:
                    t.fail(name + " full disk", "said 'wrote' although it failed", out)
    finally:
        run(["umount", mnt])


# -------------------------------------------------------------------------------------------------- kills

def h5_same(args, a, b):
    code, out = run([args.h5_same, a, b])
    return code == 0, out


def children_of(tag):
    """Processes whose command line names `tag` or whose working folder is `tag` or under it (children
    inherit the folder of the command, and name their outputs relative to it)."""
    pids = []
    tag = os.path.abspath(tag)
    for d in os.listdir("/proc"):
        if not d.isdigit() or int(d) == os.getpid():
            continue
        try:
            cmd = open("/proc/%s/cmdline" % d, "rb").read().replace(b"\0", b" ").decode("utf-8", "replace")
            cwd = os.readlink("/proc/%s/cwd" % d)
        except OSError:
            continue
        if "robustness.py" in cmd:
            continue
        if tag in cmd or cwd == tag or cwd.startswith(tag + os.sep):
            pids.append(int(d))
    return pids


def kill_and_rerun(args, t, name, cmd, cwd, wait_for, compare, rng, tries=6, max_delay=1.0):
    """Start cmd, kill it with SIGKILL once wait_for() is true plus a random delay (up to max_delay s, halved
    at each further attempt, so that a fast machine still gets a kill in), check for orphans and partial
    files, rerun to the end and compare(). A run that finished before the kill is tried again from a folder
    holding only the files it held at the start."""
    keep = {f: open(os.path.join(cwd, f), "rb").read() for f in os.listdir(cwd)
            if os.path.isfile(os.path.join(cwd, f))}
    for attempt in range(tries):
        t.inputs += 1
        e = dict(os.environ)
        e.setdefault("OMP_NUM_THREADS", "1")
        if SANITIZER_LOGS:
            e.update(sanitizer_env(os.path.join(SANITIZER_LOGS, "killed%06d" % next(_case_ids))))
        p = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=e)
        t0 = time.time()
        while p.poll() is None and not wait_for() and time.time() - t0 < 600:
            time.sleep(0.01)
        time.sleep(rng.uniform(0.0, max_delay) * 0.5 ** attempt)
        if p.poll() is not None:
            t.skipped.append("%s: finished before the kill (attempt %d)" % (name, attempt + 1))
            t.inputs -= 1
            shutil.rmtree(cwd)
            os.makedirs(cwd)
            for f, data in keep.items():
                open(os.path.join(cwd, f), "wb").write(data)
            continue
        p.send_signal(signal.SIGKILL)
        p.wait()
        time.sleep(1.0)
        orphans = children_of(cwd)
        if orphans:
            t.fail(name, "orphan processes after SIGKILL: %s" % orphans)
            for o in orphans:
                try:
                    os.kill(o, signal.SIGKILL)
                except OSError:
                    pass
        code, out = run(cmd, cwd=cwd, timeout=900)
        if code != 0:
            t.fail(name, "rerun after the kill exited %s" % code, out)
            return
        ok, why = compare()
        if not ok:
            t.fail(name, "rerun after the kill differs from the uninterrupted run", why)
        left = temps_in(cwd)
        if left:
            t.partial += 1
            t.fail(name, "temporary files left after the rerun: %s" % left[:5])
        return
    t.fail(name, "could not kill the run before it finished in %d tries" % tries)


def part_kill(args, t, only_simulate=False):
    rng = random.Random(int(time.time()))
    base = os.path.join(args.work, "kill")
    shutil.rmtree(base, ignore_errors=True)
    os.makedirs(base)
    data = os.path.join(args.src, "tests", "dem_scenes", "data")
    # simulate: a charging run of 4 circles, checkpointed after every circle.
    for d in ("ref", "killed"):
        os.makedirs(os.path.join(base, "sim", d))
        for f in ("tiny-charging.toml",):
            shutil.copy(os.path.join(data, f), os.path.join(base, "sim", d, f))
    sim = [args.stockline, "simulate", "tiny-charging.toml", "--set", "charge.circles=4", "--threads", "1", "-q",
           "--out", "r.h5"]
    code, out = run(sim, cwd=os.path.join(base, "sim", "ref"), timeout=900)
    if code != 0:
        t.fail("simulate reference", "exit %s" % code, out)
    else:
        kd = os.path.join(base, "sim", "killed")
        kill_and_rerun(args, t, "simulate SIGKILL + resume", sim, kd,
                       lambda: os.path.exists(os.path.join(kd, "r.h5.resume", "resume.h5")),
                       lambda: h5_same(args, os.path.join(base, "sim", "ref", "r.h5"), os.path.join(kd, "r.h5")), rng)
        # A killed run rerun with another seed is not resumed: said on stderr, started fresh.
        t.inputs += 1
        e = dict(os.environ, OMP_NUM_THREADS="1")
        p = subprocess.Popen(sim[:-2] + ["--out", "s.h5"], cwd=kd, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, env=e)
        t0 = time.time()
        while p.poll() is None and not os.path.exists(os.path.join(kd, "s.h5.resume", "resume.h5")) and \
                time.time() - t0 < 600:
            time.sleep(0.05)
        if p.poll() is None:
            p.send_signal(signal.SIGKILL)
            p.wait()
            code, out = run(sim[:-2] + ["--out", "s.h5", "--seed", "5"], cwd=kd, timeout=900)
            if code != 0 or "starting the run from the beginning" not in out:
                t.fail("simulate resume with another seed", "exit %s, not said to start fresh" % code, out)
        else:
            t.skipped.append("simulate seed change: finished before the kill")
    # simulate: a lifted-cylinder repose run, checkpointed after each stage (poured, settled, lifted).
    rp_cfg = os.path.join(args.src, "configs", "scenes", "repose-coke-cylinder-quick.toml")
    for d in ("ref", "killed"):
        os.makedirs(os.path.join(base, "repose", d))
    rp = [args.stockline, "simulate", rp_cfg, "--set", "pour.mass_kg=0.01", "--threads", "1", "-q", "--out", "r.h5"]
    code, out = run(rp, cwd=os.path.join(base, "repose", "ref"), timeout=900)
    if code != 0:
        t.fail("simulate repose reference", "exit %s" % code, out)
    else:
        kd = os.path.join(base, "repose", "killed")
        kill_and_rerun(args, t, "simulate repose SIGKILL + resume", rp, kd,
                       lambda: os.path.exists(os.path.join(kd, "r.h5.resume", "resume.h5")),
                       lambda: h5_same(args, os.path.join(base, "repose", "ref", "r.h5"), os.path.join(kd, "r.h5")), rng)
    if only_simulate:
        return
    # calibrate (analytic objective): resumed from its history.
    calib_cfg = os.path.join(args.src, "configs", "calibration", "analytic_demo.toml")
    for d in ("ref", "killed"):
        os.makedirs(os.path.join(base, "cal", d))
    cal = [args.stockline, "calibrate", calib_cfg, "--out", "h.h5", "--json", "-q"]
    code, ref_out = run(cal, cwd=os.path.join(base, "cal", "ref"))

    def cal_same():
        code, out = run(cal, cwd=os.path.join(base, "cal", "killed"))
        try:
            a, b = json.loads(ref_out), json.loads(out)
        except ValueError:
            return False, out
        # What a resumed run replays instead of running differs by construction; the rest must not.
        for j in (a, b):
            j.pop("history", None)
            j.pop("wall_s", None)
            for k in ("replayed", "run_now"):
                j.get("evaluations", {}).pop(k, None)
        strip = lambda j: json.dumps(j, sort_keys=True)
        return strip(a) == strip(b), strip(a)[:300] + " vs " + strip(b)[:300]

    kd = os.path.join(base, "cal", "killed")
    kill_and_rerun(args, t, "calibrate SIGKILL + resume", cal, kd, lambda: True, cal_same, rng, tries=6,
                   max_delay=0.25)
    # study accuracy (growth-model study, child processes): no orphan child, same result.
    study_cfg = os.path.join(args.src, "configs", "studies", "growth-nodes.toml")
    for d in ("ref", "killed"):
        os.makedirs(os.path.join(base, "acc", d))
    acc = [args.stockline, "study", "accuracy", study_cfg, "--out", "s.h5", "-q"]
    run(acc, cwd=os.path.join(base, "acc", "ref"), timeout=900)
    kd = os.path.join(base, "acc", "killed")
    # A child runs once a process other than the study works in the folder (the children inherit it and
    # name their outputs relative to it); the kill comes while one runs.
    kill_and_rerun(args, t, "study accuracy SIGKILL + resume", acc + ["--json"], kd,
                   lambda: len(children_of(kd)) > 1,
                   lambda: h5_same(args, os.path.join(base, "acc", "ref", "s.h5"), os.path.join(kd, "s.h5")), rng,
                   max_delay=2.0)
    # study sweep of two tiny charging cases: finished cases skipped, the killed one resumed.
    for d in ("ref", "killed"):
        os.makedirs(os.path.join(base, "sweep", d))
        for f in ("tiny-charging.toml", "tiny-charging-b.toml", "tiny-sweep.toml"):
            shutil.copy(os.path.join(data, f), os.path.join(base, "sweep", d, f))
    sw = [args.stockline, "study", "sweep", "tiny-sweep.toml", "--set", "charge.circles=3", "--threads", "1", "-q",
          "--out", "o"]
    run(sw, cwd=os.path.join(base, "sweep", "ref"), timeout=900)
    kd = os.path.join(base, "sweep", "killed")

    def sweep_same():
        for c in ("tiny-charging.h5", "tiny-charging-b.h5"):
            ok, why = h5_same(args, os.path.join(base, "sweep", "ref", "o", c), os.path.join(kd, "o", c))
            if not ok:
                return False, c + ": " + why
        return True, ""

    kill_and_rerun(args, t, "study sweep SIGKILL + resume", sw, kd,
                   lambda: os.path.exists(os.path.join(kd, "o", "tiny-charging.h5.resume", "resume.h5")) or
                   os.path.exists(os.path.join(kd, "o", "tiny-charging-b.h5.resume", "resume.h5")), sweep_same, rng)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--stockline", required=True)
    ap.add_argument("--bad-h5", required=True)
    ap.add_argument("--read-all", default=None,
                    help="read_all_h5: every damaged HDF5 file is also read object by object through H5Reader")
    ap.add_argument("--h5-same", required=True)
    ap.add_argument("--src", required=True)
    ap.add_argument("--work", default=None)
    ap.add_argument("--part", action="append", default=[])
    ap.add_argument("--limit", type=int, default=0)
    ap.add_argument("--limit-configs", type=int, default=None, help="--limit of the configs part only (0: all)")
    ap.add_argument("--limit-data", type=int, default=None, help="--limit of the data part only (0: all)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--report", default=None)
    ap.add_argument("--sanitizer-logs", default=None,
                    help="folder for sanitizer reports: run the commands with ASAN/UBSAN/LSAN options that stop "
                         "at the first report and write it there (a --stockline built with the asan preset)")
    ap.add_argument("--no-plot", action="store_true",
                    help="data part without its plot cases (under the sanitizers: plot's work is done by Python, "
                         "which they do not instrument)")
    ap.add_argument("--seed", type=int, default=None,
                    help="seed of the --limit sample of the configs and data parts (default: fixed seeds)")
    args = ap.parse_args()
    global SANITIZER_LOGS
    if args.sanitizer_logs:
        SANITIZER_LOGS = os.path.abspath(args.sanitizer_logs)
        shutil.rmtree(SANITIZER_LOGS, ignore_errors=True)
        os.makedirs(SANITIZER_LOGS)
    args.stockline = os.path.abspath(args.stockline)
    args.bad_h5 = os.path.abspath(args.bad_h5)
    args.read_all = os.path.abspath(args.read_all) if args.read_all else None
    args.h5_same = os.path.abspath(args.h5_same)
    args.src = os.path.abspath(args.src)
    args.work = os.path.abspath(args.work or tempfile.mkdtemp(prefix="stockline_robust_"))
    os.makedirs(args.work, exist_ok=True)
    parts = args.part or ["configs", "data", "outputs", "disk", "kill"]
    t = Tally()
    t0 = time.time()
    for part in parts:
        p0 = time.time()
        tt = Tally()
        if part == "configs":
            part_configs(args, tt, args.limit if args.limit_configs is None else args.limit_configs)
        elif part == "data":
            part_data(args, tt, args.limit if args.limit_data is None else args.limit_data)
        elif part == "outputs":
            part_outputs(args, tt)
        elif part == "disk":
            part_disk(args, tt)
        elif part in ("kill", "kill-simulate"):
            part_kill(args, tt, only_simulate=part == "kill-simulate")
        else:
            sys.exit("unknown part " + part)
        print("%-14s %5d inputs, %3d failures, %.0f s" % (part, tt.inputs, len(tt.failures), time.time() - p0))
        t.merge(tt)
    summary = {"inputs": t.inputs, "exit_codes": t.by_code, "crashes": t.crashes, "exit1_on_bad_input": t.exit1,
               "partial_files": t.partial, "overwritten_inputs": t.overwritten, "unnamed": t.unnamed,
               "sanitizer_reports": t.reports if SANITIZER_LOGS else None,
               "cases_with_suppressed_leaks": t.suppressed if SANITIZER_LOGS else None,
               "failures": len(t.failures), "notes": t.skipped, "wall_s": round(time.time() - t0, 1),
               "parts": parts}
    for what, why, out in t.failures[:40]:
        print("FAIL %s: %s\n    %s" % (what, why, out.strip().replace("\n", "\n    ")[-400:]))
    print(json.dumps(summary, indent=1))
    if args.report:
        with open(args.report, "w") as h:
            json.dump(summary, h, indent=1)
    return 1 if t.failures else 0


if __name__ == "__main__":
    sys.exit(main())
