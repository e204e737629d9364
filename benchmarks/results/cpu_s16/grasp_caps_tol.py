"""Session 14's caps table again at the envs' new solver tolerance 1e-6: the scripted Sawyer
Lift grasp (16 worlds x 60 control steps, the same reset keys) at Newton / line-search caps
8/8, 5/8, 4/8, 3/8, against 8/8 at 1e-6."""
import time
from manimorph_jax import xla_env
xla_env.configure()
import jax, numpy as np
from manimorph_jax import env as env_lib, scripted
W, T = 16, 60
params = scripted.LiftParams()
out = {}
for caps in [(8, 8), (5, 8), (4, 8), (3, 8)]:
    env = env_lib.make_env("Sawyer", "lift", env_lib.EnvConfig(
        control="osc", solver_iterations=caps[0], ls_iterations=caps[1], solver_tolerance=1e-6))
    def run(key, env=env):
        s0 = env_lib.batch_reset(env, key, W)
        def body(s, _):
            s = env_lib.batch_step(env, s, scripted.lift_policy(params, s.obs))
            return s, (s.reward, s.metrics["env/success"], s.data.qpos)
        return jax.lax.scan(body, s0, None, length=T)[1]
    t = time.perf_counter()
    r, succ, qpos = [np.asarray(x) for x in jax.jit(run)(jax.random.PRNGKey(0))]
    ok = succ > 0
    first = [int(np.argmax(ok[:, w])) if ok[:, w].any() else None for w in range(W)]
    out[str(caps)] = dict(qpos=qpos)
    print(caps, f"{time.perf_counter() - t:.0f}s", "worlds lifted", int(ok.any(0).sum()), "/", W, "first", first,
          "mean return %.2f" % r.sum(0).mean(), flush=True)
ref = out["(8, 8)"]["qpos"]
for k, v in out.items():
    d = np.abs(v["qpos"] - ref).max(axis=(1, 2))
    print(k, "max qpos diff vs 8/8 (tolerance 1e-6) at steps 5,15,30,60:", [f"{d[i]:.1e}" for i in (4, 14, 29, 59)])
