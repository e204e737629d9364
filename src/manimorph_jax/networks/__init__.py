"""Policy and value networks: ManiMorph / All Nodes, MetaMorph, ModuMorph (Flax linen).

    from manimorph_jax.networks import make_networks, ManiMorphConfig
    nets = make_networks(ManiMorphConfig(), f_obs=F, f_ctx=C, num_tasks=3)
    params = nets.init(key, obs)                      # {"policy": ..., "value": ...}
    mean, log_std = nets.policy_apply(params, obs)    # [B, N, A_SLOT] each
    value = nets.value_apply(params, obs)             # [B]

Distribution functions live in manimorph_jax.networks.distributions. See docs/NETWORKS.md.
"""

from manimorph_jax.networks.configs import (
    DTYPES,
    MANIMORPH_VARIANTS,
    ManiMorphConfig,
    MetaMorphConfig,
    ModuMorphConfig,
)
from manimorph_jax.networks.networks import (
    NetworkConfig,
    Networks,
    PolicyNetwork,
    ValueNetwork,
    make_networks,
)

__all__ = [
    "DTYPES",
    "MANIMORPH_VARIANTS",
    "ManiMorphConfig",
    "MetaMorphConfig",
    "ModuMorphConfig",
    "NetworkConfig",
    "Networks",
    "PolicyNetwork",
    "ValueNetwork",
    "make_networks",
]
