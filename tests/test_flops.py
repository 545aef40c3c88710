"""Multiply-adds of one forward pass: the measured counts against hand counts of a tiny config."""

import pytest

from plancomm.config import Config
from plancomm.flops import forward_macs, macs_per_model
from plancomm.names import NUM_ACTIONS

TINY = {"grid_size": 4, "vision_range": None, "frames": 2, "hidden": 8}
D_IN = 8 * 2  # 4 entities x (row, col) per frame, 2 frames
H = 8  # hidden width
EMBED = 8  # IC's symbol and action embeddings


def heads(hidden: int) -> int:
    """Actor (5 logits) and critic (1 value) on the last hidden layer."""
    return hidden * NUM_ACTIONS + hidden


def test_nocomm_and_ldc_match_a_hand_count():
    trunk = D_IN * H + H * H  # two hidden layers
    assert forward_macs(Config(model="nocomm", **TINY)) == trunk + heads(H)
    one_bit = (D_IN + 1) * H + H * H + heads(H) + H * 1  # the bit in, one speaker logit out
    assert forward_macs(Config(model="ldc", **TINY)) == one_bit
    k, m = 3, 2  # one-hot tokens in, M x K logits out
    wide = (D_IN + m * k) * H + H * H + heads(H) + H * m * k
    assert forward_macs(Config(model="ldc", message_range=k, message_count=m, **TINY)) == wide


def test_intention_communication_matches_a_hand_count():
    horizon, k, m = 2, 3, 2
    cfg = Config(model="ic", horizon=horizon, message_range=k, message_count=m, **TINY)
    encoder = (D_IN + m * EMBED) * H
    policy = H * H + H * NUM_ACTIONS  # pi_act: a hidden layer, then the action logits
    critic = H * H + H * 1
    itgm = horizon * (policy + (H + EMBED) * H)  # each imagined step: pi_act, then W_trans
    attention = horizon * H * 3 * H + 2 * horizon * horizon * H  # QKV, then QK^T and AV
    mgn = attention + 2 * H * H + H * m * k  # two hidden layers, N_comp heads of N_sym
    assert forward_macs(cfg) == encoder + policy + critic + itgm + mgn


def test_the_count_does_not_depend_on_the_batch_and_bad_input_is_refused():
    cfg = Config(model="ic", **TINY)
    assert forward_macs(cfg, batch=1) == forward_macs(cfg, batch=7)
    counts = macs_per_model({m: Config(model=m, **TINY) for m in ("ldc", "ic")})
    assert counts["ic"] > 5 * counts["ldc"]
    with pytest.raises(ValueError, match="batch must be an int >= 1, got 0"):
        forward_macs(cfg, batch=0)
    with pytest.raises(ValueError, match="configs is empty"):
        macs_per_model({})
