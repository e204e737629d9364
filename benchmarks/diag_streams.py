"""Several groups' physics one after the other vs at the same time on several GPU streams.

    python benchmarks/diag_streams.py [--scenes Sawyer_Lift IIWA_Door Jaco_Wipe] [--batch 683]
        [--steps 8] [--variants separate one streams streams_rollout] [--single] [--out DIR]

The multi-env's groups are latency-bound on the H100 (BENCHMARKS.md, "Multi-env throughput",
session 22: one world costs 1.35 ms per substep, 683 worlds 2-4 ms), and their programs run one
after the other on the device's one compute stream, so their latencies add up. This times the
same groups' physics (`steps` control steps of 25 vmapped mjx.step substeps, a uniform random
ctrl per control step, from each scene's initial state) four ways, each variant in its own
process (an XLA failure aborts only that one):

  separate         one program per group, dispatched back to back (what the trainer does)
  one              one program, the groups one after the other in every control step
  streams          `one`, with each group's control step annotated to its own GPU stream
                   (jax.experimental.compute_on "gpu_stream:<i>"; XLA's stream annotation)
  streams_rollout  one program, each group's whole rollout on its own stream

It prints, per variant, the compile time (wall; `separate`'s programs compile at once in
threads, as the trainer's), the time per control step of all groups together,
and the largest difference of the final qpos from `separate`'s (the streams only move work in
time, so it must be 0 or float noise); `--single` also times one world per group (launch
latency). On a CPU the annotations are ignored (a check of the code path, not of speed).
Results: DIR/streams.json and a table on stdout.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import time

# In the order they run: the baseline, then the most concurrency, then the per-step streams and
# their one-program control (a stage cut short keeps the first ones).
VARIANTS = ("separate", "streams_rollout", "streams", "one")
SUBSTEPS = 25


def check_scenes(parser: argparse.ArgumentParser, scenes: list[str]) -> None:
    """A bad `--scenes` name: one line naming it and the valid choices (before any compile)."""
    from manimorph_jax import scenes as scn

    for s in scenes:
        robot, _, task = s.partition("_")
        try:
            scn.scene_name(robot, task)
        except scn.SceneError as e:
            parser.error(f"--scenes {s}: {e}")


def _groups(scenes: list[str], batch: int):
    """[(mjx model, batched initial data, ctrl low, ctrl high)] per scene, at `batch` worlds."""
    import jax
    import jax.numpy as jnp
    from mujoco import mjx

    from manimorph_jax import scenes as scn
    from manimorph_jax.env import CONTACT_CAP, SOLVER_CAPS, with_solver_caps

    out = []
    for scene in scenes:
        robot, task = scene.split("_")
        sc = scn.with_contact_cap(scn.load_scene(robot, task), CONTACT_CAP)  # the envs' caps
        mx = with_solver_caps(sc.mjx_model, *SOLVER_CAPS)
        d = mjx.make_data(mx).replace(qpos=jnp.asarray(sc.spec.init_qpos))
        db = jax.tree.map(lambda x: jnp.broadcast_to(x, (batch,) + x.shape), d)
        lo, hi = mx.actuator_ctrlrange[:, 0], mx.actuator_ctrlrange[:, 1]
        out.append((mx, db, lo, hi))
    return out


def on_stream(fn, stream: int):
    """`fn` with its computation annotated to GPU stream `stream` (XLA's stream annotation),
    under either spelling of jax.experimental.compute_on: a context manager taking the compute
    type (jax 0.10) or, from jax 0.11, a function wrapper taking `compute_type` and
    `out_memory_spaces` (session 23's H200 call failed on the old spelling)."""
    import inspect

    import jax
    from jax.experimental import compute_on as co

    ctype = f"gpu_stream:{stream}"
    if "out_memory_spaces" in inspect.signature(co.compute_on).parameters:
        return co.compute_on(fn, compute_type=ctype, out_memory_spaces=jax.memory.Space.Device)

    def wrapped(*args):
        with co.compute_on(ctype):
            return fn(*args)
    return wrapped


def _programs(variant: str, groups, steps: int):
    """(list of (jitted fn, args)) whose calls, in order, run `steps` control steps of every
    group; each fn returns its groups' final datas."""
    import jax

    from manimorph_jax.controllers import step_fn

    step = step_fn(False)

    def control_step(m, lo, hi, d, key):
        ctrl = jax.random.uniform(key, (d.qpos.shape[0], m.nu), minval=lo, maxval=hi)

        def one(d, c):
            d = d.replace(ctrl=c)
            return jax.lax.fori_loop(0, SUBSTEPS, lambda i, d: step(m, d), d)
        return jax.vmap(one)(d, ctrl)

    def rollout(m, lo, hi, d, key):
        def body(d, k):
            return control_step(m, lo, hi, d, k), None
        return jax.lax.scan(body, d, jax.random.split(key, steps))[0]

    keys = jax.random.split(jax.random.PRNGKey(0), len(groups))
    if variant == "separate":
        return [(jax.jit(lambda d, k, g=g: rollout(g[0], g[2], g[3], d, k)), (g[1], k))
                for g, k in zip(groups, keys)]
    def annotated(fns):  # group i's unit on stream i + 1 (variant one: no annotation)
        return fns if variant == "one" else [on_stream(f, i + 1) for i, f in enumerate(fns)]

    # Per group: a jitted control step (one, streams) or rollout (streams_rollout), the unit a
    # stream annotation wraps.
    if variant in ("one", "streams"):
        ctl = annotated([jax.jit(lambda d, k, g=g: control_step(g[0], g[2], g[3], d, k))
                         for g in groups])

        def all_steps(datas, keys):
            def body(ds, ks):  # ks[i]: group i's key for this step, as in its rollout's scan
                out = []
                for i, d in enumerate(ds):
                    out.append(ctl[i](d, ks[i]))
                return tuple(out), None
            step_keys = jax.numpy.stack([jax.random.split(k, steps) for k in keys], axis=1)
            return jax.lax.scan(body, datas, step_keys)[0]
    elif variant == "streams_rollout":
        whole = annotated([jax.jit(lambda d, k, g=g: rollout(g[0], g[2], g[3], d, k))
                           for g in groups])

        def all_steps(datas, keys):
            return tuple(whole[i](d, k) for i, (d, k) in enumerate(zip(datas, keys)))
    else:
        raise ValueError(f"unknown variant {variant!r}; valid choices: {', '.join(VARIANTS)}")
    return [(jax.jit(all_steps), (tuple(g[1] for g in groups), keys))]


def _outputs(res) -> list:
    return [d for r in res for d in (r if isinstance(r, tuple) else (r,))]


def child(variant: str, scenes: list[str], batch: int, steps: int, single: bool) -> dict:
    import jax
    import numpy as np

    from manimorph_jax import xla_env

    res: dict = {"device": str(jax.devices()[0].device_kind), "variant": variant}
    for b in ([1] if single else []) + [batch]:
        progs = _programs(variant, _groups(scenes, b), steps)
        t = time.perf_counter()
        lowered = {i: fn.lower(*a) for i, (fn, a) in enumerate(progs)}
        res[f"lower_s_b{b}"] = time.perf_counter() - t
        # Several programs (`separate`) compile at once in threads, as the trainer's do.
        done, each, wall = xla_env.compile_all(lowered)
        compiled = [done[i] for i in range(len(progs))]
        res[f"compile_s_b{b}"] = wall
        res[f"compile_s_each_b{b}"] = [each[i] for i in range(len(progs))]
        outs = jax.block_until_ready([c(*a) for c, (_, a) in zip(compiled, progs)])  # warm-up
        t = time.perf_counter()
        for _ in range(2):
            outs = [c(*a) for c, (_, a) in zip(compiled, progs)]
        jax.block_until_ready(outs)
        dt = (time.perf_counter() - t) / 2
        res[f"ms_per_control_step_b{b}"] = 1e3 * dt / steps
        res[f"env_steps_per_s_b{b}"] = len(scenes) * b * steps / dt
        finals = _outputs(outs)
        res[f"qpos_b{b}"] = [np.asarray(d.qpos).tolist() for d in finals]
        print(json.dumps({k: v for k, v in res.items() if k.endswith(f"b{b}") and not k.startswith("qpos")}),
              flush=True)
    return res


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenes", nargs="+", default=["Sawyer_Lift", "IIWA_Door", "Jaco_Wipe"])
    p.add_argument("--batch", type=int, default=683, help="worlds per group")
    p.add_argument("--steps", type=int, default=8, help="control steps per timed call")
    p.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=VARIANTS)
    p.add_argument("--single", action="store_true", help="also time one world per group")
    p.add_argument("--timeout", type=float, default=300.0, help="seconds per variant")
    p.add_argument("--out", default="benchmarks/results/streams")
    p.add_argument("--child", default=None, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:  # inside a variant's process
        from manimorph_jax import xla_env

        xla_env.configure()
        res = child(args.child, args.scenes, args.batch, args.steps, args.single)
        print("RESULT " + json.dumps(res), flush=True)
        return 0
    check_scenes(p, args.scenes)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    for v in args.variants:
        t = time.perf_counter()
        cmd = [sys.executable, __file__, "--child", v, "--scenes", *args.scenes, "--batch",
               str(args.batch), "--steps", str(args.steps)] + (["--single"] if args.single else [])
        try:
            cp = subprocess.run(cmd, env=dict(os.environ, PYTHONUNBUFFERED="1"),
                                capture_output=True, text=True, timeout=args.timeout)
            text = cp.stdout + cp.stderr
        except subprocess.TimeoutExpired as e:
            text = e.stdout.decode() if isinstance(e.stdout, bytes) else (e.stdout or "")
            text += f"\nTIMEOUT after {args.timeout:.0f} s"
        (out / f"{v}.log").write_text(text)
        lines = [ln for ln in text.splitlines() if ln.startswith("RESULT ")]
        r = json.loads(lines[-1][7:]) if lines else {"error": text.strip().splitlines()[-3:]}
        r["wall_s"] = time.perf_counter() - t
        results[v] = r
        print(f"== {v}: " + json.dumps({k: x for k, x in r.items() if not k.startswith("qpos")}), flush=True)
        _compare(results, args.batch, args.single)
        (out / "streams.json").write_text(json.dumps(  # after every variant
            {v: {k: x for k, x in r.items() if not k.startswith("qpos")} for v, r in results.items()}, indent=2))
    print(f"{'variant':<16} {'compile s':>10} {'ms/ctrl step':>13} {'env steps/s':>12} "
          f"{'max |dqpos|':>12} {'1-world ms':>11}")
    for v, r in results.items():
        if f"compile_s_b{args.batch}" not in r:
            print(f"{v:<16} failed: {' | '.join(r.get('error', []))[:300]}")
            continue
        print(f"{v:<16} {r[f'compile_s_b{args.batch}']:>10.1f} {r[f'ms_per_control_step_b{args.batch}']:>13.2f} "
              f"{r[f'env_steps_per_s_b{args.batch}']:>12,.0f} {r.get('max_abs_dqpos', float('nan')):>12.2e} "
              f"{r.get('ms_per_control_step_b1', float('nan')):>11.2f}")
    return 0


def _compare(results: dict, batch: int, single: bool) -> None:
    """Each variant's largest final-qpos difference from `separate`'s (max over batch sizes)."""
    import numpy as np

    ref = results.get("separate", {})
    for r in results.values():
        diffs = [float(np.max(np.abs(np.asarray(a) - np.asarray(b))))
                 for k in ([f"qpos_b{batch}"] + (["qpos_b1"] if single else []))
                 if k in r and k in ref for a, b in zip(r[k], ref[k])]
        if diffs:
            r["max_abs_dqpos"] = max(diffs)


if __name__ == "__main__":
    raise SystemExit(main())
