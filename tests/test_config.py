"""Unit tests of :mod:`plancomm.config`: defaults, validation, the scheme and model defaults,
the dict round trip, the agent factory, and the command line generated from the fields."""

from __future__ import annotations

import dataclasses
import json

import pytest

from plancomm.agents import LDCAgent, NoCommAgent
from plancomm.config import Config, make_agent


def test_config_defaults_are_table7():
    cfg = Config(scheme="rolling")
    assert (cfg.lr, cfg.gamma, cfg.critic_coef, cfg.message_coef) == (1e-3, 0.99, 0.5, 0.1)
    assert (cfg.frames, cfg.hidden, cfg.layers, cfg.max_cycles) == (4, 64, 2, 200)
    assert cfg.lr_final == 1e-5  # the text's clip
    assert (cfg.message_range, cfg.message_count) == (2, 1)  # LDC: one bit
    assert Config().scheme == "episode"  # "updates are performed at the end of each episode"


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("model", "transformer"),
        ("scheme", "online"),
        ("num_envs", 0),
        ("total_env_steps", 0),
        ("rollout_steps", 0),
        ("gamma", 1.5),
        ("gamma", -0.1),
        ("gae_lambda", 1.01),
        ("lr", 0.0),
        ("lr_final", 5e-3),
        ("lr_final", -1e-5),
        ("frames", 0),
        ("message_range", 1),
        ("message_count", 0),
        ("eval_episodes", 0),
        ("grid_size", 1),
        ("vision_range", -1),
        ("max_cycles", 0),
        ("obs_encoding", "polar"),
    ],
)
def test_config_rejects_bad_values(field, value):
    with pytest.raises(ValueError, match=field):
        Config(**{field: value})


@pytest.mark.parametrize(
    ("field", "value"),
    [("hidden", 0), ("layers", 0), ("max_grad_norm", -1.0), ("max_grad_norm", 0.0)],
)
def test_config_rejects_unusable_network_settings(field, value):
    with pytest.raises(ValueError, match=field):
        Config(**{field: value})


def test_config_round_trips_through_a_dict_and_json():
    cfg = Config(
        model="nocomm",
        grid_size=10,
        vision_range=2,
        scheme="rolling",
        num_envs=7,
        max_grad_norm=None,
        seed=3,
    )
    data = cfg.to_dict()
    assert data["vision_range"] == 2
    assert data["max_grad_norm"] is None
    assert set(data) == {f.name for f in dataclasses.fields(Config)}
    assert Config.from_dict(data) == cfg
    assert Config.from_dict(json.loads(json.dumps(data))) == cfg


def test_config_from_dict_rejects_unknown_keys():
    data = Config().to_dict() | {"learning_rate": 0.1}
    with pytest.raises(ValueError, match="learning_rate"):
        Config.from_dict(data)


def test_make_agent_builds_the_named_model():
    ldc = make_agent(
        Config(model="ldc", grid_size=5, vision_range=1, message_range=4, message_count=2)
    )
    assert isinstance(ldc, LDCAgent)
    assert (ldc.message_range, ldc.message_count) == (4, 2)
    assert ldc.obs_dim == 11  # partial view: 8 coordinates + 3 flags
    nocomm = make_agent(Config(model="nocomm", grid_size=5))
    assert isinstance(nocomm, NoCommAgent)
    assert nocomm.obs_dim == 8


def test_none_takes_the_scheme_and_model_settings():
    from plancomm.config import SCHEME_SETTINGS
    from plancomm.names import MESSAGE_SPACE

    for scheme, settings in SCHEME_SETTINGS.items():
        cfg = Config(scheme=scheme)
        assert {k: getattr(cfg, k) for k in settings} == settings
        assert Config(scheme=scheme, num_envs=3, lr=2e-4).num_envs == 3  # given values stand
    for model, space in MESSAGE_SPACE.items():
        cfg = Config(model=model)
        assert (cfg.message_range, cfg.message_count) == (space or (None, None))
        assert cfg.talks == (space is not None)
        assert make_agent(cfg).talks == cfg.talks


@pytest.mark.parametrize("field", ["message_range", "message_count"])
def test_a_message_setting_on_a_silent_model_is_an_error(field):
    with pytest.raises(ValueError, match=f"{field}=3.*nocomm"):
        Config(model="nocomm", **{field: 3})


def test_every_environment_argument_is_a_config_field():
    from plancomm.env.core import GridConfig

    env_fields = {f.name for f in dataclasses.fields(GridConfig)}
    assert env_fields <= {f.name for f in dataclasses.fields(Config)}
    cfg = Config(
        grid_size=7,
        vision_range=1,
        max_cycles=9,
        obs_encoding="absolute",
        shuffle_goals=False,
        forced_communication=True,
        normalize=False,
    )
    env = cfg.env_config()
    assert {n: getattr(env, n) for n in env_fields} == {n: getattr(cfg, n) for n in env_fields}


def test_every_field_has_a_docstring():
    from plancomm.config import field_docs

    docs = field_docs(Config)
    missing = [f.name for f in dataclasses.fields(Config) if not docs.get(f.name)]
    assert not missing
    assert docs["grid_size"].startswith("X of the X x X grid")  # inherited from GridConfig


def test_the_train_command_line_defaults_are_configs():
    from plancomm.cli import build_parser

    args = build_parser().parse_args(["train", "--out", "x"])
    parsed = Config(**{f.name: getattr(args, f.name) for f in dataclasses.fields(Config)})
    assert parsed == Config()
    for f in dataclasses.fields(Config):  # before resolution too: the raw defaults agree
        assert getattr(args, f.name) == f.default, f.name


def test_every_config_field_is_a_train_flag():
    from plancomm.cli import build_parser

    argv = [
        "train",
        "--out",
        "x",
        "--model",
        "ic",
        "--scheme",
        "rolling",
        "--grid-size",
        "8",
        "--vision-range",
        "none",
        "--forced-communication",
        "--no-shuffle-goals",
        "--no-normalize",
        "--max-grad-norm",
        "none",
        "--lr",
        "2e-4",
        "--horizon",
        "2",
        "--message-range",
        "4",
        "--no-straight-through",
    ]
    args = build_parser().parse_args(argv)
    cfg = Config(**{f.name: getattr(args, f.name) for f in dataclasses.fields(Config)})
    assert (cfg.model, cfg.scheme, cfg.grid_size, cfg.vision_range) == ("ic", "rolling", 8, None)
    assert cfg.forced_communication and not cfg.shuffle_goals and not cfg.normalize
    assert (cfg.max_grad_norm, cfg.lr, cfg.horizon, cfg.message_range) == (None, 2e-4, 2, 4)
    assert cfg.message_count == 8 and not cfg.straight_through  # the model's count stands
    assert cfg.num_envs == 64  # the rolling scheme's


def test_the_soft_bit_models_are_the_agents_that_hear_soft_bits():
    from plancomm.agents import AGENT_CLASSES
    from plancomm.names import SOFT_BIT_MODELS

    assert set(SOFT_BIT_MODELS) == {m for m, c in AGENT_CLASSES.items() if c.hears_soft_bits}
