#!/usr/bin/env python3
"""The C kernel under AddressSanitizer (issue 8: "an AddressSanitizer run in a benchmark").

    .venv/bin/python -m benchmarks.asan_kernel [--all-seeded] [--fuzz 2000] [--keep] [--json]
    (bench_pp.py --asan runs it too)

What it does, in a temporary directory (the tree's own _kernel*.so is never touched):
1. builds every extension setup.py lists (_kernel and the ros layer's result writer,
   stance reader and trajectory reader) with setup.py's own build_ext (their sources and
   flags: _kernel.c, _tracer.c, ..., ros/_stance_reader.c, whatever setup.py lists)
   with ``CFLAGS="-fsanitize=address -fno-omit-frame-pointer -g"
   LDFLAGS=-fsanitize=address``, into the temporary directory, next to a copy of the
   package's Python sources;
2. a canary: a 4-int heap buffer read at index 4, built and run the same way, must be
   reported by ASan (so "0 errors" below means something);
3. runs, with ``LD_PRELOAD=$(gcc -print-file-name=libasan.so)`` and
   ``ASAN_OPTIONS=detect_leaks=0`` (CPython's own allocations are not leaks to chase here),
   pytest on copies of test/test_kernel_trace_distance.py, test_kernel_ipr.py,
   test_ros_fast_path.py, test_ros_stance_reader.py, test_ros_trajectory_reader.py and
   test_core_pair_answers.py (the modules' hostile inputs:
   shapes, dtypes, NaN, inf, huge values, non-contiguous and read-only arrays, random
   hostile systems and bytes; those files present) and test/test_core_tracing.py
   without its 500-stance cdd comparison (its first 2 chunks of 50 stances only;
   --all-seeded: all 10), and the force-margin kernel's tests of test_core_forces.py (those
   named *margin_kernel*: against HiGHS, hostile arguments, a singular basis), a plugin
   asserting that the ASan builds are the ones imported;
4. a raw fuzz of the C entry points themselves (no Python wrapper in front): random shapes,
   strides, dtypes, lengths and magnitudes to ``_kernel.trace``, ``_kernel.signed_distance``,
   ``_kernel.stance_polygon``, ``_kernel.contact_set`` and ``stance_polygon_framed`` (on
   its frames' bytes, cut or padded), ``stance_model(_framed)`` (the objects made in C),
   ``stance_model_values`` (on the tables' bytes, cut, padded or misaligned),
   ``_kernel.margin_state*`` and the ros layer's
   ``_result_writer.answer_query`` (random bytes, offsets and counts),
   ``_trajectory_reader.read_trajectory`` (random and forged bytes), ``_kernel.pair_keys``,
   and real stances of 1-6 contacts x 3-256 generators through build_model + check.
ASan aborts the process at its first error and writes its report to ``asan.<pid>`` files;
the summary counts those reports ("0 errors" when there are none).
"""
from __future__ import annotations

import argparse
import glob
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
PACKAGE = "robust_equilibrium_ros"
SANITIZE = ["-fsanitize=address", "-fno-omit-frame-pointer", "-g"]
FLAGS = ["-std=c99", "-O1", *SANITIZE, "-fPIC", "-shared"]     # the canary
CANARY = r"""
#include <stdlib.h>
int oob(int i) { int *a = malloc(4 * sizeof(int)); int v; a[0] = 1; v = a[i]; free(a); return v; }
"""
#: the C module's tests (those present are run): hostile inputs, twins, the fast path
TEST_FILES = ("test_kernel_trace_distance.py", "test_kernel_ipr.py", "test_ros_fast_path.py",
              "test_core_tracing.py", "test_core_direct.py", "test_core_trace_reference.py",
              "test_kernel_pair_margins.py", "test_kernel_dynamic_region.py",
              "test_kernel_force_qp.py", "test_ros_stance_reader.py",
              "test_core_contact_set_c.py", "test_core_pp_one_call.py",
              "test_ros_trajectory_reader.py", "test_core_pair_answers.py")
#: the force-margin kernel's tests (_margin_kernel.c against HiGHS, hostile arguments, a
#: singular basis): the file, its tests named *margin_kernel*
MARGIN_TEST_FILES = ("test_core_forces.py",)
MARGIN_TESTS = "margin_kernel"
PLUGIN = """
import os
def pytest_sessionstart(session):
    from robust_equilibrium_ros import _kernel
    from robust_equilibrium_ros.ros import _result_writer, _stance_reader, _trajectory_reader
    for module in (_kernel, _result_writer, _stance_reader, _trajectory_reader):
        assert module.__file__.startswith(os.environ["ASAN_TREE"]), module.__file__
"""
FUZZ = r"""
import warnings
import numpy as np
warnings.simplefilter('ignore')
from robust_equilibrium_ros import EquilibriumError, _kernel, build_from_arrays, build_model
from robust_equilibrium_ros.ros import _result_writer, _trajectory_reader
from robust_equilibrium_ros.ros import cdr
from robust_equilibrium_ros.examples import random_stance, random_coms

rng = np.random.default_rng(802016)
calls = refused = 0

def array(shape, kind):
    a = rng.standard_normal(shape) * 10.0 ** rng.integers(-300, 300)
    if kind == 1: a = a.astype(np.float32)
    if kind == 2: a = np.asfortranarray(a) if a.ndim == 2 else a
    if kind == 3 and a.size: a.flat[rng.integers(a.size)] = rng.choice([np.nan, np.inf, -np.inf])
    if kind == 4: a = np.repeat(a, 2, axis=-1)[..., ::2]          # a strided view
    if kind == 5: a = a.astype(np.int64)
    return a

def shape(ndim_max=3):
    return tuple(int(v) for v in rng.integers(0, 9, size=int(rng.integers(0, ndim_max + 1))))

for _ in range(FUZZ_COUNT):
    p, n = int(rng.integers(0, 9)), int(rng.integers(0, 40))
    kinds = rng.choice(6, size=4, p=[0.6, 0.08, 0.08, 0.08, 0.08, 0.08])
    M = array((p, n) if rng.random() < 0.8 else shape(), kinds[0])
    L = array((2, n) if rng.random() < 0.8 else shape(), kinds[1])
    b = array((p,) if rng.random() < 0.8 else shape(), kinds[2])
    d = rng.standard_normal(2) * 10.0 ** rng.integers(-300, 300, size=2)
    try:
        _kernel.trace(M, L, b, float(d[0]), float(d[1]), int(rng.integers(-5, 3000)))
    except (ValueError, TypeError, OverflowError):
        refused += 1
    calls += 1
    e, q, m = int(rng.integers(0, 12)), int(rng.integers(0, 12)), int(rng.integers(0, 50))
    rows = array((e, 3) if rng.random() < 0.8 else shape(), kinds[3])
    pieces = np.column_stack([rng.standard_normal((q, 4)),
                              np.sort(rng.standard_normal((q, 2)) * 1e3, axis=1)])
    if rng.random() < 0.2:
        pieces[:, 5] = np.inf
    points = array((m, 2) if rng.random() < 0.8 else shape(), int(rng.choice(6)))
    out = np.empty(max(0, m + int(rng.integers(-1, 2)) * (rng.random() < 0.2)))
    try:
        _kernel.signed_distance(rows, pieces, points, bool(rng.random() < 0.5), out)
    except (ValueError, TypeError):
        refused += 1
    calls += 1

    # stance_polygon (_stance.c): raw stance arrays of any shape, dtype and magnitude
    k = int(rng.integers(0, 7))
    fields = [array((k, 3) if rng.random() < 0.8 else shape(), int(rng.choice(6)))
              for _ in range(3)]
    friction = (float(rng.uniform(-0.5, 2.0)) if rng.random() < 0.6
                else array((k,) if rng.random() < 0.7 else shape(), int(rng.choice(6))))
    tangents = fields[2] if rng.random() < 0.5 else None
    try:
        _kernel.stance_polygon(fields[0] * 1e-300 if rng.random() < 0.5 else fields[0],
                               fields[1], friction, float(rng.choice([54.0, 0.0, np.nan])),
                               tangents, 9.81, int(rng.integers(3, 40)),
                               float(rng.choice([0.0, 2.0])), int(rng.integers(0, 3)))
    except (ValueError, TypeError):
        refused += 1
    calls += 1

    # contact_set (_stance_frames.c): the same raw stance arrays; then
    # stance_polygon_framed (_stance.c) on the frames' bytes, cut, padded or with a k
    # that does not fit them
    try:
        answer = _kernel.contact_set(fields[0], fields[1], friction,
                                     float(rng.choice([54.0, 0.0, np.nan])), tangents,
                                     float(rng.choice([9.81, 0.0])))
    except (ValueError, TypeError):
        refused += 1
        answer = None
    calls += 1
    if answer is not None:
        frames = answer[0]
        cut = int(rng.integers(-16, 16))
        frames = frames[:len(frames) + cut] if cut < 0 else frames + rng.bytes(cut)
        try:
            _kernel.stance_polygon_framed(frames, answer[1] + int(rng.integers(-1, 2)),
                                          float(rng.choice([500.0, 1e-300])),
                                          int(rng.integers(3, 40)),
                                          float(rng.choice([0.0, 2.0])),
                                          int(rng.integers(0, 3)))
        except (ValueError, TypeError):
            refused += 1
        calls += 1
    # stance_model and stance_model_framed (_stance.c): the objects made around an answer
    try:
        model = _kernel.stance_model(fields[0], fields[1], friction, 54.0, tangents, 9.81,
                                     int(rng.integers(3, 40)), 0.0, int(rng.integers(0, 3)),
                                     "inner", 0.0)
        if not isinstance(model, (tuple, type(None))):
            model.check(rng.standard_normal((5, 3)))
            stance = model.stance
            _kernel.stance_model_framed(stance, stance._frames, stance._k, 500.0,
                                        int(rng.integers(3, 40)), 0.0,
                                        int(rng.integers(0, 3)), "outer", 0.0)
    except (ValueError, TypeError):
        refused += 1
    calls += 1

    # stance_model_values (_stance.c): the three tables' bytes of any value, cut, padded,
    # misaligned, with a k that does not fit them
    values = b"".join(np.ascontiguousarray(f, dtype=np.float64).tobytes()
                      for f in fields if f.dtype.kind in "fiu")
    cut = int(rng.integers(-16, 16))
    values = values[:len(values) + cut] if cut < 0 else values + rng.bytes(cut)
    if rng.random() < 0.2:
        values = memoryview(b"\0" + values)[1:]
    try:
        _kernel.stance_model_values(values, k + int(rng.integers(-1, 2)), friction,
                                    float(rng.choice([54.0, 0.0, np.nan])), 9.81,
                                    int(rng.integers(3, 40)), float(rng.choice([0.0, 2.0])),
                                    int(rng.integers(0, 3)), "inner", 0.0)
    except (ValueError, TypeError):
        refused += 1
    calls += 1

    # answer_query (ros/_result_writer.c): offsets, counts and regions around the message
    query = rng.bytes(int(rng.integers(0, 400)))
    tables = (array((e, 3) if rng.random() < 0.8 else shape(), kinds[3]), pieces)
    try:
        _result_writer.answer_query(query, int(rng.integers(-8, 400)), int(rng.integers(-2, 10)),
                                    bool(rng.random() < 0.5), rng.bytes(int(rng.integers(0, 40))),
                                    rng.bytes(4 * int(rng.integers(0, 10))), *tables,
                                    bool(rng.random() < 0.5), int(rng.integers(-1, 4)),
                                    float(rng.choice([1e-9, -1.0, np.nan])), 1, 2)
    except (ValueError, TypeError, OverflowError):
        refused += 1
    calls += 1

    # read_trajectory (ros/_trajectory_reader.c): random bytes, and a trajectory's with
    # words forged and bytes cut
    n = int(rng.integers(0, 6))
    data = bytearray(cdr.encode_multidof_trajectory(cdr.Header(1, 2, "w"), rng.normal(size=(n, 3)),
                                                    rng.normal(size=(n, 3))))
    if len(data) > 8 and rng.random() < 0.7:
        at = 4 * int(rng.integers(1, len(data) // 4))
        data[at - 4:at] = int(rng.choice([0, 1, 2 ** 31, 2 ** 32 - 1,
                                          int(rng.integers(0, 2 ** 32))])).to_bytes(4, "little")
    data = bytes(data[:int(rng.integers(0, len(data) + 1))]) if rng.random() < 0.5 else bytes(data)
    _trajectory_reader.read_trajectory(data if rng.random() < 0.9 else rng.bytes(64))
    calls += 1

    # pair_keys (_dynamic.c): shapes, dtypes, NaN, inf
    rows_k = int(rng.integers(0, 9))
    try:
        _kernel.pair_keys(array((rows_k, 3) if rng.random() < 0.8 else shape(), kinds[0]),
                          array((rows_k, 3) if rng.random() < 0.8 else shape(), kinds[1]),
                          float(rng.choice([1e4, -1.0, np.nan])),
                          array((rows_k, 2), kinds[2]), array((rows_k, 4), kinds[3]),
                          np.zeros(rows_k if rng.random() < 0.8 else 3, dtype=bool),
                          np.zeros(rows_k, dtype=bool if rng.random() < 0.8 else np.uint8))
    except (ValueError, TypeError):
        refused += 1
    calls += 1

    # margin_state (_margin_kernel.c): shapes, dtypes, bases in and out of range, CoMs
    # and wrenches with NaN, capsules of another kind
    rows_m = array((int(rng.integers(0, 12)), 6) if rng.random() < 0.8 else shape(), kinds[0])
    basis = rng.integers(-2, 14, size=5 if rng.random() < 0.8 else int(rng.integers(0, 8)))
    w = int(rng.integers(0, 6))
    try:
        state = _kernel.margin_state(rows_m, array((6,), kinds[1]), float(rng.choice([1.0, -1.0])),
                                     array((3,), kinds[0]), int(rng.integers(-1, 4)))
        if rng.random() < 0.8:
            _kernel.margin_state_basis(state, basis)
        call = _kernel.margin_state_coms if rng.random() < 0.5 else _kernel.margin_state_wrenches
        call(state if rng.random() < 0.9 else rows_m,
             array((w, int(rng.integers(0, 8))), kinds[2]), np.empty(w),
             np.empty(w, dtype=np.int64), int(rng.integers(-1, 50)))
    except (ValueError, TypeError, OverflowError):
        refused += 1
    calls += 1

stances, failures = 0, []
for contacts in range(1, 7):
    for gens in (3, 4, 8, 16, 64, 256):
        stance = random_stance(rng, contacts, max_tilt=np.radians(60))
        for emax in (0.0, 5.0):
            stances += 1
            try:
                model = build_model(stance, "pp", gens, emax)
            except EquilibriumError as error:     # a refusal, not a memory error
                failures.append(f"{contacts} contacts x {gens}, emax {emax}: {error}")
                continue
            model.check(random_coms(rng, stance, 1000))
            for method in ("pp", "qf"):        # the one-call path on the same stance
                try:
                    build_from_arrays(np.array(stance.points), np.array(stance.normals),
                                      0.3, 54.0, None, 9.81, method, gens,
                                      emax if method == "pp" else 0.0)
                except (EquilibriumError, ValueError) as error:
                    if method == "pp":
                        failures.append(f"direct {contacts} x {gens}: {error}")
print(f"FUZZ {calls} raw calls ({refused} refused), {stances} stance builds + checks"
      + (f" ({len(failures)} EquilibriumError: {'; '.join(failures)})" if failures else ""))
"""


def compile_shared(source, output: str) -> None:
    """``source``: one C file or a list of them (the _kernel module: setup.py's sources)."""
    include = sysconfig.get_paths()["include"]
    sources = [source] if isinstance(source, str) else list(source)
    subprocess.run(["gcc", *FLAGS, f"-I{include}", *sources, "-o", output], check=True,
                   capture_output=True, text=True)



def build_kernel(work: str) -> list[str]:
    """setup.py's own extensions (their sources and flags: the _kernel module and the ros
    layer's result writer) with ASan added, built in ``work``; the paths of the built
    modules, relative to the build's lib directory, _kernel's first."""
    env = dict(os.environ, CFLAGS=" ".join(SANITIZE), LDFLAGS="-fsanitize=address")
    subprocess.run([sys.executable, "setup.py", "-q", "build_ext", "--build-lib",
                    os.path.join(work, "lib"), "--build-temp", os.path.join(work, "build"),
                    "--force"], cwd=ROOT, env=env, check=True, capture_output=True, text=True)
    lib = os.path.join(work, "lib")
    built = sorted(os.path.relpath(path, lib) for path in
                   glob.glob(os.path.join(lib, PACKAGE, "**", "*.so"), recursive=True))
    kernel = [path for path in built if os.path.basename(path).startswith("_kernel")]
    if len(kernel) != 1 or len(built) < 2:
        raise RuntimeError(f"setup.py build_ext gave {built}")
    return kernel + [path for path in built if path not in kernel]


def asan_env(tree: str, logs: str) -> dict:
    libasan = subprocess.run(["gcc", "-print-file-name=libasan.so"], capture_output=True,
                             text=True, check=True).stdout.strip()
    if not os.path.isabs(libasan) or not os.path.exists(libasan):
        raise RuntimeError(f"gcc has no libasan.so ({libasan!r})")
    env = dict(os.environ)
    env.update({"LD_PRELOAD": libasan, "ASAN_TREE": tree,
                "ASAN_OPTIONS": f"detect_leaks=0:log_path={logs}/asan:verify_asan_link_order=0",
                "PYTHONPATH": os.pathsep.join([tree, env.get("PYTHONPATH", "")]).rstrip(os.pathsep),
                "PYTHONDONTWRITEBYTECODE": "1"})
    return env


def reports(logs: str) -> list[str]:
    found = []
    for path in sorted(glob.glob(os.path.join(logs, "asan.*"))):
        with open(path, errors="replace") as handle:
            text = handle.read()
        if "ERROR: AddressSanitizer" in text:
            found.append(text)
    return found


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--all-seeded", action="store_true",
                        help="all 10 chunks of test_core_tracing's 500-stance comparison")
    parser.add_argument("--fuzz", type=int, default=2000, help="raw fuzz iterations")
    parser.add_argument("--keep", action="store_true", help="keep the temporary directory")
    parser.add_argument("--json", action="store_true", help="last line: a JSON summary")
    args = parser.parse_args(argv)
    work = tempfile.mkdtemp(prefix="asan_kernel_")
    tree, logs = os.path.join(work, "tree"), os.path.join(work, "logs")
    os.makedirs(logs)
    result = {"workdir": work}
    try:
        shutil.copytree(os.path.join(ROOT, PACKAGE), os.path.join(tree, PACKAGE),
                        ignore=shutil.ignore_patterns("*.so", "__pycache__"))
        shutil.copytree(os.path.join(ROOT, "test"), os.path.join(tree, "test"),
                        ignore=shutil.ignore_patterns("__pycache__"))
        modules = build_kernel(work)
        for module in modules:
            shutil.copy(os.path.join(work, "lib", module), os.path.join(tree, module))
        # every extension instrumented, not only the first one built
        result["nm_asan"] = all("__asan_report_load8" in subprocess.run(
            ["nm", "-D", os.path.join(work, "lib", module)], capture_output=True,
            text=True).stdout for module in modules)
        with open(os.path.join(work, "canary.c"), "w") as handle:
            handle.write(CANARY)
        compile_shared(os.path.join(work, "canary.c"), os.path.join(work, "canary.so"))
        with open(os.path.join(tree, "asan_check.py"), "w") as handle:
            handle.write(PLUGIN)
        env = asan_env(tree, logs)
        result["libasan"] = env["LD_PRELOAD"]
        result["flags"] = f"CFLAGS='{' '.join(SANITIZE)}' LDFLAGS=-fsanitize=address"
        # 2. the canary must be caught
        canary_logs = os.path.join(work, "canary_logs")
        os.makedirs(canary_logs)
        library = os.path.join(work, "canary.so")
        subprocess.run([sys.executable, "-c", f"import ctypes; ctypes.CDLL({library!r}).oob(4)"],
                       env=asan_env(tree, canary_logs), capture_output=True, text=True)
        result["canary_caught"] = any("heap-buffer-overflow" in r for r in reports(canary_logs))
        # 3. the kernel's tests
        chunks = range(10) if args.all_seeded else range(2)
        select = [os.path.join("test", "test_core_tracing.py")
                  + f"::test_trace_matches_cdd_on_seeded_stances[{c}]" for c in chunks]
        files = [os.path.join("test", name) for name in TEST_FILES
                 if os.path.exists(os.path.join(tree, "test", name))]
        result["test_files"] = [os.path.basename(f) for f in files]
        base = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p",
                "asan_check", "-m", "not long", "--rootdir", tree]
        pytest_run = subprocess.run(base + files + ["-k", "not test_trace_matches_cdd_on_"
                                                    "seeded_stances"],
                                    cwd=tree, env=env, capture_output=True, text=True)
        seeded_run = subprocess.run(base + select, cwd=tree, env=env,
                                    capture_output=True, text=True)
        margin_files = [os.path.join("test", name) for name in MARGIN_TEST_FILES
                        if os.path.exists(os.path.join(tree, "test", name))][:1]
        if not margin_files:
            raise RuntimeError(f"none of {MARGIN_TEST_FILES} in test/")
        margin_run = subprocess.run(base + margin_files + ["-k", MARGIN_TESTS], cwd=tree,
                                    env=env, capture_output=True, text=True)
        result["margin_test_file"] = os.path.basename(margin_files[0])
        result["pytest"] = _last_line(pytest_run)
        result["pytest_seeded"] = _last_line(seeded_run)
        result["pytest_margin"] = _last_line(margin_run)
        result["pytest_exit"] = [pytest_run.returncode, seeded_run.returncode,
                                 margin_run.returncode]
        # 4. raw fuzz
        fuzz = subprocess.run([sys.executable, "-c", FUZZ.replace("FUZZ_COUNT", str(args.fuzz))],
                              cwd=tree, env=env, capture_output=True, text=True)
        result["fuzz"] = _last_line(fuzz)
        result["fuzz_exit"] = fuzz.returncode
        found = reports(logs)
        result["errors"] = len(found)
        result["reports"] = [r[:4000] for r in found]
        crashed = [code for code in result["pytest_exit"] + [fuzz.returncode] if code != 0]
        result["summary"] = _summary(result, args, crashed, chunks)
    except (subprocess.CalledProcessError, RuntimeError, OSError) as error:
        detail = getattr(error, "stderr", "") or ""
        result["errors"] = None
        result["summary"] = f"could not run: {error} {detail.strip()[-500:]}"
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    print(result["summary"])
    for text in result.get("reports", []):
        print(text)
    if args.json:
        print(json.dumps(result))
    return 0 if result.get("errors") == 0 and "could not" not in result["summary"] else 1


def _last_line(done) -> str:
    lines = (done.stdout.strip() or done.stderr.strip() or "no output").splitlines()
    return lines[-1]


def _summary(result, args, crashed, chunks) -> str:
    verdict = ("**0 errors**" if result["errors"] == 0 else f"**{result['errors']} ASan "
               "report(s)** (below / in the JSON)")
    seeded = " --all-seeded" if args.all_seeded else ""
    return (f"Command: `python -m benchmarks.asan_kernel{seeded} --fuzz {args.fuzz}`. The "
            f"extensions setup.py lists (_kernel and the ros layer's result writer, stance "
            f"reader and trajectory reader) built by its build_ext (their sources and "
            f"flags) with `{result['flags']}` (instrumented: "
            f"{result['nm_asan']}), loaded with `LD_PRELOAD={result['libasan']}`, "
            f"`ASAN_OPTIONS=detect_leaks=0`. Canary (a heap read one past a 4-int buffer) "
            f"caught: {result['canary_caught']}. "
            f"{' + '.join(result['test_files'])} without the seeded comparison: "
            f"{result['pytest']}; test_core_tracing.py seeded chunks {list(chunks)} "
            f"({50 * len(chunks)} stances vs cdd): {result['pytest_seeded']}; "
            f"{result['margin_test_file']} -k {MARGIN_TESTS} (the force-margin kernel): "
            f"{result['pytest_margin']}; raw fuzz of the "
            f"C entry points: {result['fuzz']}. Result: {verdict}"
            + (f"; non-zero exits: {crashed}" if crashed else "") + ".")


if __name__ == "__main__":
    sys.exit(main())
