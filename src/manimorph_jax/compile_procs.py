"""Tracing programs in parallel worker processes, compiling them here.

Tracing MJX is serial Python: one process traces a 12-group multi-env for minutes before XLA
starts (BENCHMARKS.md). Here each job runs in its own Python process, which builds its
programs and exports them (`jax.export`, portable StableHLO); this process loads each export
as soon as it arrives and compiles it in a thread (XLA releases the GIL while it compiles).
N jobs then trace in about the time of the slowest one, on a machine with N free CPUs.

    compiled, info = compile_in_processes("manimorph_jax.foo:build", [{"n": 1}, {"n": 2}])

A builder is `"module:function"` or `"path/to/file.py:function"`. It is called with one job's
keyword arguments (JSON values) and returns `{key: (jitted_function, args)}`: keys are tuples
of str/int, args a tuple of arrays or jax.ShapeDtypeStruct. It must build the same program
this process would, from the job's arguments alone. A compiled program is called like the
jitted function, positionally, with arrays of the same shapes, dtypes and pytree structure;
it runs on the default device (no shardings or donation are carried over).

Compiled executables are not sent back instead: on XLA:CPU (jaxlib 0.10) one deserialised in
another process crashes, even for a three-line program.
"""

from __future__ import annotations

import concurrent.futures
import importlib
import importlib.util
import json
import os
import pathlib
import pickle
import re
import subprocess
import sys
import tempfile
import time
from typing import Any, Callable, Mapping, Sequence


def default_workers(n_jobs: int) -> int:
    """Worker processes for n_jobs jobs by default: one per job up to the CPUs less one, where
    there are >= 2 jobs and >= 4 CPUs; else 0 (trace in this process)."""
    cpus = os.cpu_count() or 1
    return min(n_jobs, cpus - 1) if n_jobs >= 2 and cpus >= 4 else 0


def _load_builder(spec: str) -> Callable[..., Mapping[Any, Any]]:
    mod_name, sep, fn = spec.rpartition(":")
    if not sep or not mod_name or not fn:
        raise ValueError(f"bad builder {spec!r}; expected 'module:function' or 'file.py:function'")
    if mod_name.endswith(".py"):
        path = pathlib.Path(mod_name).resolve()
        spec_ = importlib.util.spec_from_file_location(path.stem, path)
        if spec_ is None or spec_.loader is None:
            raise ValueError(f"cannot import builder file {mod_name}")
        mod = importlib.util.module_from_spec(spec_)
        sys.modules[path.stem] = mod
        spec_.loader.exec_module(mod)
    else:
        mod = importlib.import_module(mod_name)
    return getattr(mod, fn)


def _export_flat(fn, args) -> tuple[bytes, Any, Any]:
    """fn(*args) exported over flat leaves (custom pytree nodes need no export registration);
    returns (serialised export, in treedef, out treedef)."""
    import jax

    leaves, in_tree = jax.tree.flatten(tuple(args))
    out_tree = []

    def flat(*xs):
        out = fn(*jax.tree.unflatten(in_tree, xs))
        o, t = jax.tree.flatten(out)
        out_tree.append(t)
        return o

    specs = [jax.ShapeDtypeStruct(x.shape, x.dtype) for x in leaves]
    exp = jax.export.export(jax.jit(flat))(*specs)
    return bytes(exp.serialize()), in_tree, out_tree[-1]


def _worker(builder: str, job_path: str, out_path: str) -> None:
    """Runs in the child: build, export, pickle to out_path."""
    t0 = time.perf_counter()
    from manimorph_jax import xla_env

    xla_env.configure()
    job = json.loads(pathlib.Path(job_path).read_text())
    fn = _load_builder(builder)
    t1 = time.perf_counter()
    programs = {k: _export_flat(f, args) for k, (f, args) in fn(**job).items()}
    result = {"programs": programs, "import_s": t1 - t0, "trace_s": time.perf_counter() - t1}
    tmp = out_path + ".tmp"
    with open(tmp, "wb") as f:
        pickle.dump(result, f, protocol=pickle.HIGHEST_PROTOCOL)
    os.replace(tmp, out_path)


def _child_env(platform: str) -> dict[str, str]:
    env = dict(os.environ)
    # The child lowers for this process's platform (platform-specific lowering rules, e.g.
    # linear algebra on GPU, are only there with the platform's plugin loaded); it allocates
    # device memory only as it needs it, so that many children share one GPU.
    env["JAX_PLATFORMS"] = platform
    env.setdefault("XLA_PYTHON_CLIENT_PREALLOCATE", "false")
    src = str(pathlib.Path(__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH", "")) if p)
    return env


def _error_line(stderr: str) -> str:
    """The exception line of a child's traceback (else its last line)."""
    lines = [ln.strip() for ln in stderr.strip().splitlines() if ln.strip()]
    errors = [ln for ln in lines if re.match(r"^[A-Za-z_][\w.]*(Error|Exception|Exit)\b", ln)]
    return (errors or lines or ["no error output"])[-1]


class Program:
    """An exported program: traceable inside other programs (through its export, without
    re-tracing its Python) and, once compiled, callable like the function it came from."""

    def __init__(self, exported, in_tree, out_tree):
        self.exported, self._in_tree, self._out_tree = exported, in_tree, out_tree
        self.compiled = None

    @property
    def in_tree(self):
        """The pytree structure of its positional arguments."""
        return self._in_tree

    @property
    def out_shapes(self):
        """Its outputs as a pytree of jax.ShapeDtypeStruct."""
        import jax

        return jax.tree.unflatten(self._out_tree, [jax.ShapeDtypeStruct(a.shape, a.dtype)
                                                   for a in self.exported.out_avals])

    def lower(self):
        import jax

        specs = [jax.ShapeDtypeStruct(a.shape, a.dtype) for a in self.exported.in_avals]
        return jax.jit(self.exported.call).lower(*specs)

    def __call__(self, *args):
        import jax

        leaves = self._in_tree.flatten_up_to(tuple(args))
        if self.compiled is None or any(isinstance(x, jax.core.Tracer) for x in leaves):
            out = self.exported.call(*leaves)  # inside a trace (or not compiled yet)
        else:
            out = self.compiled(*leaves)
        return jax.tree.unflatten(self._out_tree, out)


def _load(blob: bytes, in_tree, out_tree, platform: str) -> Program:
    import jax

    exp = jax.export.deserialize(bytearray(blob))
    if platform not in exp.platforms:
        raise RuntimeError(f"exported for {exp.platforms}, not {platform}")
    return Program(exp, in_tree, out_tree)


def compile_in_processes(builder: str, jobs: Sequence[Mapping[str, Any]],
                         workers: int | None = None, threads: int | None = None,
                         log: Callable[[str], None] | None = None,
                         on_done: Callable[[int, dict, dict], None] | None = None,
                         after_traces: Callable[[dict[Any, Program]], Mapping[Any, Any]] | None = None,
                         ) -> tuple[dict[Any, Any], dict[str, Any]]:
    """Traces each job in its own process (`workers` at a time, default: all) and compiles
    its programs here, `threads` at a time (default: all). Returns ({key: Program}, info).

    info: "wall_s", "jobs" (per job: import_s, trace_s, wall_s until its programs arrived),
    "compile_s" ({key: seconds of its own compile}). `on_done(i, programs, compile_s)` is
    called in this thread with job i's compiled programs as soon as they are all compiled,
    while other jobs may still trace or compile. `after_traces(programs)`, called here once
    every job's programs have arrived (not yet compiled, but traceable), may return more
    {key: jax.stages.Lowered} (e.g. programs that take the others' outputs); they compile
    in the same pool and come back compiled in the result. A failed job raises RuntimeError
    naming it with the last line of its error output.
    """
    import jax

    platform = {"gpu": "cuda"}.get(jax.default_backend(), jax.default_backend())
    log = log or (lambda s: None)
    t0 = time.perf_counter()
    out: dict[Any, Any] = {}
    info: dict[str, Any] = {"jobs": [None] * len(jobs), "compile_s": {}}
    children: list[subprocess.Popen] = []
    with tempfile.TemporaryDirectory(prefix="compile_procs_") as tmp, \
            concurrent.futures.ThreadPoolExecutor(max(1, min(workers or len(jobs), len(jobs)))) \
            as procs, concurrent.futures.ThreadPoolExecutor(threads or 64) as compilers:
        def trace(i: int):
            job_path, out_path = os.path.join(tmp, f"job{i}.json"), os.path.join(tmp, f"out{i}.pkl")
            pathlib.Path(job_path).write_text(json.dumps(dict(jobs[i])))
            t = time.perf_counter()
            p = subprocess.Popen(
                [sys.executable, "-c",
                 "import sys; from manimorph_jax.compile_procs import _worker; "
                 "_worker(sys.argv[1], sys.argv[2], sys.argv[3])",
                 builder, job_path, out_path],
                env=_child_env(platform), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                text=True)
            children.append(p)
            _, err = p.communicate()
            if p.returncode != 0 or not os.path.exists(out_path):
                raise RuntimeError(f"trace job {i} ({builder} {json.dumps(dict(jobs[i]))[:200]}) "
                                   f"failed with exit code {p.returncode}: {_error_line(err)}")
            with open(out_path, "rb") as f:
                res = pickle.load(f)
            res["wall_s"] = time.perf_counter() - t
            return i, res

        def compile_one(key, lowered):
            t = time.perf_counter()
            return key, lowered.compile(), time.perf_counter() - t

        pending: dict[Any, Any] = {}  # compile future -> job index (None: after_traces')
        left: dict[Any, int] = {}  # job -> programs still compiling
        mine: dict[Any, dict] = {}
        loaded: dict[Any, Program] = {}
        waiting = {procs.submit(trace, i) for i in range(len(jobs))}

        def submit(i, key, lowered):
            c = compilers.submit(compile_one, key, lowered)
            pending[c] = i
            left[i] = left.get(i, 0) + 1
            waiting.add(c)

        def on_compiled(fut):
            i = pending.pop(fut)
            key, compiled, sec = fut.result()
            if key in loaded:
                loaded[key].compiled = compiled
                compiled = loaded[key]
            out[key] = mine.setdefault(i, {})[key] = compiled
            info["compile_s"][key] = sec
            left[i] -= 1
            if left[i] == 0 and i is not None:
                done = mine.pop(i)
                log(f"job {i + 1}/{len(jobs)} compiled after {time.perf_counter() - t0:.1f} s "
                    f"(longest compile {max(info['compile_s'][k] for k in done):.1f} s)")
                if on_done is not None:
                    on_done(i, done, {k: info["compile_s"][k] for k in done})

        def on_traced(fut, traced: int):
            i, res = fut.result()
            programs = res.pop("programs")
            info["jobs"][i] = res
            log(f"job {i + 1}/{len(jobs)} traced after {time.perf_counter() - t0:.1f} s "
                f"(import {res['import_s']:.1f} s, trace+export {res['trace_s']:.1f} s, "
                f"{len(programs)} programs)")
            for key, (blob, in_tree, out_tree) in programs.items():
                loaded[key] = _load(blob, in_tree, out_tree, platform)
                submit(i, key, loaded[key].lower())
            if traced == len(jobs) and after_traces is not None:
                t = time.perf_counter()
                extra = after_traces(dict(loaded))
                log(f"traced {len(extra)} more program(s) here in {time.perf_counter() - t:.1f} s")
                for key, lowered in extra.items():
                    submit(None, key, lowered)

        try:
            traced = 0
            while waiting:
                finished, waiting = concurrent.futures.wait(
                    waiting, return_when=concurrent.futures.FIRST_COMPLETED)
                for fut in finished:
                    if fut in pending:
                        on_compiled(fut)
                    else:
                        traced += 1
                        on_traced(fut, traced)
        except BaseException:  # a failed job (or Ctrl-C): stop the other workers now
            for f in waiting:
                f.cancel()
            for c in children:
                c.kill()
            raise
    info["wall_s"] = time.perf_counter() - t0
    return out, info
