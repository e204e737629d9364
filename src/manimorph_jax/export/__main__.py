"""CLI: python -m manimorph_jax.export --ckpt RUN_OR_STEP_DIR --out policy.pt [--group R:T:C] [--step N]."""

from __future__ import annotations

import argparse
import logging
import sys


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m manimorph_jax.export",
        description="Export a trained policy to Torch (torch.export program + state_dict + JSON).")
    p.add_argument("--ckpt", required=True,
                   help="run directory (runs/<exp>/<run>: config.json + checkpoints/, newest step; "
                        "an MJX run may hold config.json + policy.msgpack alone) "
                        "or one step directory (<run>/checkpoints/<step>)")
    p.add_argument("--out", default="policy.pt",
                   help="program file (.pt); <stem>.state_dict.pt and <stem>.json are written beside it")
    p.add_argument("--group", default=None,
                   help="ROBOT:TASK:CONTROL group of a multi-group run whose morphology is baked in")
    p.add_argument("--step", type=int, default=None, help="checkpoint step (default: newest)")
    args = p.parse_args(argv)
    logging.getLogger("absl").setLevel(logging.ERROR)
    from manimorph_jax import xla_env

    xla_env.configure()  # before JAX starts (no effect once a backend is up, as in tests)
    from manimorph_jax import checkpoint, config
    from manimorph_jax.export import convert

    try:
        paths, meta = convert.export_checkpoint(args.ckpt, args.out, group=args.group, step=args.step)
    except (convert.ExportError, checkpoint.CheckpointError, config.ConfigError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    g, chk = meta["group"], meta["self_check"]
    print(f"exported {meta['source']['experiment']} step {meta['source']['step']} "
          f"({meta['network']['family']}, {g['robot']}:{g['task']}:{g['control']}) -> "
          + ", ".join(str(p) for p in paths.values()))
    print(f"self-check: max |torch - flax| = {chk['max_abs_diff_exported']:.2e} on {chk['inputs']} inputs "
          f"(outputs up to {chk['max_abs_output']:.3g}; tolerance {chk['tolerance']:.2e})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
