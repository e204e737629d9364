import time, sys
from manimorph_jax import xla_env
xla_env.configure()
import jax
from jax import monitoring
from manimorph_jax import config, train
ev = []
monitoring.register_event_duration_secs_listener(lambda name, dur, **kw: ev.append((name, dur)))
exp = sys.argv[1] if len(sys.argv) > 1 else "smoke"
cfg = config.apply_overrides(config.get_experiment(exp), sys.argv[2:])
tr = train.build(cfg)
t = time.perf_counter(); tr.fns.compile(log=print); print(f"compile {time.perf_counter()-t:.2f} s")
for i in range(3):
    ev.clear()
    t = time.perf_counter()
    st = tr.fns.init(jax.random.PRNGKey(i)); jax.block_until_ready(st)
    dt = time.perf_counter() - t
    comp = [d for n, d in ev if n == "/jax/core/compile/backend_compile_duration"]
    print(f"init {i}: {dt:.2f} s; {len(comp)} backend compiles, {sum(comp):.2f} s")
st2, m = tr.fns.iteration(st); jax.block_until_ready(st2); print("iteration ok", tr.fns.trace_count())
