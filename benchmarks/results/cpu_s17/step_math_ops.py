"""Session 17: StableHLO ops of Sawyer Lift's mjx.step under each outermost mjx math function."""
import re, sys, collections, inspect
from manimorph_jax import xla_env
xla_env.configure()
import jax
from mujoco import mjx
from mujoco.mjx._src import math as mmath
from manimorph_jax import env as env_lib
e = env_lib.make_env("Sawyer", "lift")
m = e.mjx_model; d = mjx.make_data(m)
txt = jax.jit(lambda d: mjx.step(m, d)).lower(d).as_text(debug_info=True)
locs = dict(re.findall(r'^#(loc\d+) = loc\((.*)\)$', txt, re.M))
def frames(l, depth=0):
    s = locs.get(l, "")
    f = re.findall(r'"([^"]+\.py)":(\d+)', s)
    if f: return f
    out = []
    for r in re.findall(r'#(loc\d+)', s):
        if depth < 30: out += frames(r, depth + 1)
    return out
# line -> function name in math.py
src = inspect.getsource(mmath).splitlines()
fn_at = {}
cur = "?"
for i, line in enumerate(src, 1):
    mm = re.match(r"def (\w+)", line)
    if mm: cur = mm.group(1)
    fn_at[i] = cur
cnt = collections.Counter(); tot = 0
for line in txt.splitlines():
    mm = re.search(r'= "?stablehlo\.\w+.* loc\(#(loc\d+)\)', line)
    if not mm: continue
    tot += 1
    fs = frames(mm.group(1))
    mf = [int(ln) for f, ln in fs if f.endswith("mjx/_src/math.py")]
    if mf:
        cnt[fn_at.get(mf[-1], "?")] += 1  # outermost math function
print("total", tot)
for k, v in cnt.most_common(20): print(v, k)
